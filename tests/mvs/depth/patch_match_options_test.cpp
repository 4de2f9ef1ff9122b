// PatchMatchOptions::Check: defaults pass; each bad value is rejected with a message that names
// the option as the CLI spells it, echoes the value and says what is allowed. ForPass: the
// options a photometric and a geometric pass run with.
#include <gtest/gtest.h>

#include <functional>
#include <limits>
#include <map>
#include <set>
#include <sstream>

#include "sdmvs/core/error.h"
#include "sdmvs/mvs/depth/full_method.h"
#include "sdmvs/mvs/depth/patch_match_options.h"

namespace sdmvs {
namespace {

std::string CheckMessage(const PatchMatchOptions& options) {
  try {
    options.Check();
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

TEST(PatchMatchOptions, DefaultsAreValid) { EXPECT_EQ(CheckMessage(PatchMatchOptions()), ""); }

TEST(PatchMatchOptions, NamedValuesEchoTheAllowedList) {
  // The lists grow as methods are added; the message form and the default's presence do not
  // change.
  PatchMatchOptions options;
  options.refine = "foo";
  const std::string refine = CheckMessage(options);
  EXPECT_EQ(refine, "--PatchMatch.refine 'foo': allowed values are none, gipuma, acmmp, spherical");
  EXPECT_NE(refine.find("none"), std::string::npos) << refine;
  struct Case {
    const char* field;
    std::string PatchMatchOptions::*member;
  };
  for (const Case& c : {Case{"cost_patch", &PatchMatchOptions::cost_patch},
                        Case{"propagation", &PatchMatchOptions::propagation},
                        Case{"geom_parts", &PatchMatchOptions::geom_parts},
                        Case{"refine", &PatchMatchOptions::refine}}) {
    SCOPED_TRACE(c.field);
    options = PatchMatchOptions();
    const std::string default_value = options.*c.member;
    options.*c.member = "";
    const std::string message = CheckMessage(options);
    const std::string prefix = std::string("--PatchMatch.") + c.field + " '': allowed values are ";
    EXPECT_EQ(message.rfind(prefix, 0), 0u) << message;
    EXPECT_NE(message.find(default_value, prefix.size()), std::string::npos) << message;
  }
  options = PatchMatchOptions();
  options.refine = "none";
  EXPECT_EQ(CheckMessage(options), "");
}

TEST(PatchMatchOptions, RangesAreEnforcedAtTheirBounds) {
  struct Case {
    const char* field;
    std::function<void(PatchMatchOptions&, int)> set;
    int low, high;
  };
  const std::vector<Case> cases = {
      {"window_radius", [](PatchMatchOptions& o, int v) { o.window_radius = v; }, 1, 15},
      {"window_step", [](PatchMatchOptions& o, int v) { o.window_step = v; }, 1, 4},
      {"num_geom_passes", [](PatchMatchOptions& o, int v) { o.num_geom_passes = v; }, 0, 5},
      {"num_view_samples", [](PatchMatchOptions& o, int v) { o.num_view_samples = v; }, 1, 64},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.field);
    for (int value : {c.low, c.high}) {
      PatchMatchOptions options;
      c.set(options, value);
      EXPECT_EQ(CheckMessage(options), "");
    }
    for (int value : {c.low - 1, c.high + 1}) {
      PatchMatchOptions options;
      c.set(options, value);
      const std::string message = CheckMessage(options);
      EXPECT_EQ(message, std::string("--PatchMatch.") + c.field + " " + std::to_string(value) +
                             ": must be in " + std::to_string(c.low) + ".." +
                             std::to_string(c.high));
    }
  }
  PatchMatchOptions options;
  options.num_iterations = 0;
  EXPECT_NE(CheckMessage(options).find("--PatchMatch.num_iterations 0"), std::string::npos);
}

// geom_parts baseline: a geometric pass gets the baseline's five matching parts (patch, cost
// scales, propagation, its scales, refinement) and keeps every other field (EM, weights, ...);
// the photometric pass keeps all of them.
TEST(PatchMatchOptions, GeometricPassesTakeTheBaselineMatchingParts) {
  PatchMatchOptions full = FullSdMvsOptions();
  ASSERT_EQ(full.geom_parts, "baseline");
  full.seed = 7;
  full.num_geom_iterations = 4;
  full.cost_scales = 2;  // the method's is the default 1; a user's 2 is reset for the geometric passes too
  const PatchMatchOptions baseline;
  const PatchMatchOptions photometric = full.ForPass(false);
  const PatchMatchOptions geometric = full.ForPass(true);
  const std::set<std::string> reset = {"cost_patch", "cost_scales", "propagation", "prop_scales",
                                       "refine"};
  std::map<std::string, std::string> full_values, photometric_values, geometric_values, baseline_values;
  const auto collect = [](std::map<std::string, std::string>& into) {
    return [&into](const char* name, const auto& value, const char*) {
      std::ostringstream text;
      text << value;
      into[name] = text.str();
    };
  };
  VisitPatchMatchOptions(full, collect(full_values));
  VisitPatchMatchOptions(photometric, collect(photometric_values));
  VisitPatchMatchOptions(geometric, collect(geometric_values));
  VisitPatchMatchOptions(baseline, collect(baseline_values));
  EXPECT_EQ(photometric_values, full_values);
  for (const auto& [name, value] : full_values) {
    SCOPED_TRACE(name);
    if (reset.count(name)) {
      EXPECT_EQ(geometric_values[name], baseline_values[name]);
      EXPECT_NE(value, baseline_values[name]);  // the full method departs in all five
    } else {
      EXPECT_EQ(geometric_values[name], value);
    }
  }
  EXPECT_FALSE(geometric.UsesInstanceMasks());
  EXPECT_EQ(photometric.refine, "spherical");
  EXPECT_EQ(geometric.refine, "acmmp");
  // geom_parts same: every pass runs the options as they are.
  full.geom_parts = "same";
  std::map<std::string, std::string> same_values;
  const PatchMatchOptions same = full.ForPass(true);
  VisitPatchMatchOptions(same, collect(same_values));
  std::map<std::string, std::string> full_same;
  VisitPatchMatchOptions(full, collect(full_same));
  EXPECT_EQ(same_values, full_same);
}

TEST(PatchMatchOptions, SigmasMustBePositiveAndFinite) {
  for (float bad : {0.0f, -1.0f, std::numeric_limits<float>::quiet_NaN(),
                    std::numeric_limits<float>::infinity()}) {
    PatchMatchOptions options;
    options.sigma_spatial = bad;
    EXPECT_EQ(CheckMessage(options).rfind("--PatchMatch.sigma_spatial ", 0), 0u) << bad;
    options = PatchMatchOptions();
    options.sigma_color = bad;
    EXPECT_EQ(CheckMessage(options).rfind("--PatchMatch.sigma_color ", 0), 0u) << bad;
  }
}

// Coarse to fine needs a geometric pass to bring the maps back to the working size.
TEST(PatchMatchOptions, PhotometricScaleIsAPowerOfTwoAndNeedsAGeometricPass) {
  for (const char* scale : {"auto", "1", "2", "4"}) {
    PatchMatchOptions options;
    options.photometric_scale = scale;
    EXPECT_EQ(CheckMessage(options), "") << scale;
  }
  for (const char* scale : {"0", "3", "8", "-2", "two", ""}) {
    PatchMatchOptions options;
    options.photometric_scale = scale;
    EXPECT_EQ(CheckMessage(options), std::string("--PatchMatch.photometric_scale '") + scale +
                                         "': allowed values are auto, 1, 2, 4");
  }
  PatchMatchOptions options;
  options.photometric_scale = "2";
  options.num_geom_passes = 0;
  EXPECT_EQ(CheckMessage(options).rfind("--PatchMatch.photometric_scale 2: needs "
                                        "--PatchMatch.num_geom_passes >= 1", 0),
            0u)
      << CheckMessage(options);
  options.photometric_scale = "1";
  EXPECT_EQ(CheckMessage(options), "");
  options.photometric_scale = "auto";  // resolves to 1 without geometric passes
  EXPECT_EQ(CheckMessage(options), "");
}

// skip_unmatched acts only where an unmatched pixel (cost >= 2 weight_ms whatever its plane)
// can never be output: not with the planar prior, which gives flat pixels an output cost, and
// not once max_output_cost reaches 2 weight_ms.
TEST(PatchMatchOptions, UnmatchedPixelsAreSkippedOnlyWhereTheyCannotBeOutput) {
  PatchMatchOptions o = FullSdMvsOptions();
  EXPECT_TRUE(o.SkipsUnmatchedPixels());
  EXPECT_TRUE(PatchMatchOptions().SkipsUnmatchedPixels());  // both methods
  PatchMatchOptions off = o;
  off.skip_unmatched = false;
  EXPECT_FALSE(off.SkipsUnmatchedPixels());
  PatchMatchOptions prior = o;
  prior.planar_prior = true;
  EXPECT_FALSE(prior.SkipsUnmatchedPixels());
  PatchMatchOptions lenient = o;
  lenient.max_output_cost = 2.0f;
  EXPECT_FALSE(lenient.SkipsUnmatchedPixels());
  PatchMatchOptions light = o;
  light.weight_ms = 0.5f;
  EXPECT_FALSE(light.SkipsUnmatchedPixels());
  light.max_output_cost = 0.9f;
  EXPECT_TRUE(light.SkipsUnmatchedPixels());
}

}  // namespace
}  // namespace sdmvs
