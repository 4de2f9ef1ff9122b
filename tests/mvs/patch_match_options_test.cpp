// PatchMatchOptions::Check: defaults pass; each bad value is rejected with a message that names
// the option as the CLI spells it, echoes the value and says what is allowed.
#include <gtest/gtest.h>

#include <functional>
#include <limits>

#include "sdmvs/core/error.h"
#include "sdmvs/mvs/patch_match_options.h"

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

}  // namespace
}  // namespace sdmvs
