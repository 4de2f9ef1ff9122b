// Presets: `default` is exactly the option defaults; the CLI applies a preset only to options
// neither the command line nor --config set.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "sdmvs/core/error.h"
#include "sdmvs/mvs/depth/preset_options.h"
#include "test_support.h"

namespace sdmvs {
namespace {

namespace fs = std::filesystem;

TEST(Preset, DefaultIsExactlyTheOptionDefaults) {
  const WorkspaceOptions w;
  const PatchMatchOptions pm;
  const PresetOptions p = PresetNamed("default");
  EXPECT_EQ(p.max_image_size, w.max_image_size);
  EXPECT_EQ(p.max_src_images, w.max_src_images);
  EXPECT_EQ(p.cost_scales, pm.cost_scales);
  EXPECT_EQ(p.num_iterations, pm.num_iterations);
  EXPECT_EQ(p.num_geom_passes, pm.num_geom_passes);
  EXPECT_EQ(p.num_geom_iterations, pm.num_geom_iterations);
  EXPECT_EQ(p.photometric_scale, pm.photometric_scale);
  const FusionOptions fu;
  EXPECT_EQ(p.max_normal_error, fu.max_normal_error);
  // Apply writes every field it names: start from other values and get the defaults back.
  WorkspaceOptions w2;
  PatchMatchOptions pm2;
  w2.max_image_size = 123;
  w2.max_src_images = 3;
  pm2.cost_scales = 3;
  pm2.num_iterations = 9;
  pm2.num_geom_passes = 0;
  pm2.num_geom_iterations = 7;
  pm2.photometric_scale = "4";
  FusionOptions fu2;
  fu2.max_normal_error = 33.0;
  p.Apply(&w2, &pm2, &fu2);
  EXPECT_EQ(w2.max_image_size, w.max_image_size);
  EXPECT_EQ(w2.max_src_images, w.max_src_images);
  EXPECT_EQ(pm2.cost_scales, pm.cost_scales);
  EXPECT_EQ(pm2.num_iterations, pm.num_iterations);
  EXPECT_EQ(pm2.num_geom_passes, pm.num_geom_passes);
  EXPECT_EQ(pm2.num_geom_iterations, pm.num_geom_iterations);
  EXPECT_EQ(pm2.photometric_scale, pm.photometric_scale);
  EXPECT_EQ(fu2.max_normal_error, fu.max_normal_error);
}

TEST(Preset, NamedPresetsAreValidAndUnknownNamesAreErrors) {
  for (const char* name : {"fast", "default", "high"}) EXPECT_NO_THROW(PresetNamed(name).Check()) << name;
  // fast does fewer sweeps at the working size than default, on capped images and fewer
  // sources; high more.
  const PresetOptions fast = PresetNamed("fast"), def = PresetNamed("default"), high = PresetNamed("high");
  const auto working_size_sweeps = [](const PresetOptions& p) {
    // auto is 1 below a megapixel (the temple-sized images these counts are about).
    return (p.photometric_scale == "2" || p.photometric_scale == "4" ? 0 : p.num_iterations) +
           p.num_geom_passes * p.num_geom_iterations;
  };
  EXPECT_GT(fast.max_image_size, 0);
  EXPECT_LT(fast.max_src_images, def.max_src_images);
  EXPECT_LT(working_size_sweeps(fast), working_size_sweeps(def));
  EXPECT_GT(working_size_sweeps(high), working_size_sweeps(def));
  EXPECT_GT(high.num_iterations, def.num_iterations);
  EXPECT_EQ(high.photometric_scale, "2");  // its 6 photometric sweeps run at half size
  EXPECT_EQ(def.photometric_scale, "auto");
  try {
    PresetNamed("quick");
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("--preset 'quick'"), std::string::npos) << e.what();
  }
}

struct Output {
  int code = -1;
  std::string out, err;
};

std::string Slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

// The --verbose banner (printed before the missing workspace is read) shows the options in
// force.
Output Banner(const std::string& args, const std::string& dir) {
  Output r;
  const std::string out = dir + "/out.txt", err = dir + "/err.txt";
  r.code = test::RunCommand("(cd '" + dir + "' && '" + test::BinaryPath("sdmvs") + "' " + args +
                                " --verbose >'" + out + "' 2>'" + err + "')",
                            nullptr);
  r.out = Slurp(out);
  r.err = Slurp(err);
  return r;
}

bool Has(const Output& r, const std::string& line) {
  return r.out.find("  " + line + "\n") != std::string::npos;
}

TEST(PresetCli, PresetSetsOptionsAndExplicitFlagsAndConfigWin) {
  SDMVS_SKIP_IF_MISSING(!fs::exists(test::BinaryPath("sdmvs")), "sdmvs is not built");
  const std::string dir = test::TempDir();
  Output r = Banner("run ws --preset fast --max_src_images 7 --PatchMatch.num_geom_passes 3", dir);
  EXPECT_EQ(r.code, 1) << r.err;  // options fine, workspace missing
  EXPECT_TRUE(Has(r, "preset = fast")) << r.out;
  EXPECT_TRUE(Has(r, "max_image_size = 640")) << r.out;       // from the preset
  EXPECT_TRUE(Has(r, "max_src_images = 7")) << r.out;         // explicit flag wins
  EXPECT_TRUE(Has(r, "num_geom_passes = 3")) << r.out;        // explicit flag wins
  EXPECT_TRUE(Has(r, "num_geom_iterations = 1")) << r.out;    // from the preset
  EXPECT_TRUE(Has(r, "photometric_scale = 2")) << r.out;      // from the preset
  EXPECT_TRUE(Has(r, "max_normal_error = 12.5")) << r.out;    // fusion's, from the preset
  r = Banner("run ws --preset fast --Fusion.max_normal_error 9", dir);
  EXPECT_TRUE(Has(r, "max_normal_error = 9")) << r.out;       // explicit flag wins

  // A value the preset set that clashes with an explicit flag is reported with its origin.
  r = Banner("run ws --preset fast --PatchMatch.num_geom_passes 0", dir);
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("error: --preset fast: --PatchMatch.photometric_scale 2: needs "
                       "--PatchMatch.num_geom_passes >= 1"),
            std::string::npos)
      << r.err;

  // A bad value is the option check's error (not a later one about resolving auto).
  r = Banner("depth ws --PatchMatch.photometric_scale 3", dir);
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("error: --PatchMatch.photometric_scale '3': allowed values are auto, 1, 2, 4"),
            std::string::npos)
      << r.err;

  r = Banner("depth ws --preset high", dir);
  EXPECT_TRUE(Has(r, "num_iterations = 6")) << r.out;
  EXPECT_TRUE(Has(r, "num_geom_passes = 3")) << r.out;
  EXPECT_TRUE(Has(r, "photometric_scale = 2")) << r.out;

  // A --config value wins over the preset too; the preset can come from the config.
  std::ofstream(dir + "/c.ini") << "[general]\npreset = fast\nmax_image_size = 320\n";
  r = Banner("run ws --config c.ini", dir);
  EXPECT_TRUE(Has(r, "preset = fast")) << r.out;
  EXPECT_TRUE(Has(r, "max_image_size = 320")) << r.out;
  EXPECT_TRUE(Has(r, "max_src_images = 5")) << r.out;

  // No --preset and --preset default print the same options.
  const Output plain = Banner("run ws", dir), def = Banner("run ws --preset default", dir);
  EXPECT_EQ(plain.out, def.out);
  EXPECT_TRUE(Has(plain, "max_src_images = 10")) << plain.out;

  r = Banner("run ws --preset quick", dir);
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("error: --preset 'quick': expected fast | default | high"), std::string::npos) << r.err;
}

}  // namespace
}  // namespace sdmvs
