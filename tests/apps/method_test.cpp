// --method: `sdmvs` sets exactly the fields where FullSdMvsOptions() departs from the defaults;
// explicit flags beat the method, and a preset still sets what it alone sets. (The method would
// beat a preset on a field both set; since the full method's cost_scales is the default 1 no
// field is set by both.)
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>

#include "sdmvs/core/error.h"
#include "sdmvs/mvs/depth/full_method.h"
#include "test_support.h"

namespace sdmvs {
namespace {

namespace fs = std::filesystem;

TEST(Method, FlagsAreTheDeparturesFromTheDefaults) {
  EXPECT_TRUE(MethodFlags("acmmp").empty());
  const auto flags = MethodFlags("sdmvs");
  std::map<std::string, std::string> set(flags.begin(), flags.end());
  EXPECT_EQ(set["--PatchMatch.cost_patch"], "deformed");
  EXPECT_EQ(set.count("--PatchMatch.cost_scales"), 0u);  // 1, the default
  EXPECT_EQ(set["--PatchMatch.deformed_where"], "crossing");
  EXPECT_EQ(set["--PatchMatch.multiscale_max_texture"], "4");
  EXPECT_EQ(set.count("--PatchMatch.min_texture"), 0u);     // 0.5, the default of both methods
  EXPECT_EQ(set.count("--PatchMatch.skip_unmatched"), 0u);  // true, likewise
  EXPECT_EQ(set["--PatchMatch.propagation"], "deformed");
  EXPECT_EQ(set["--PatchMatch.prop_scales"], "3");
  EXPECT_EQ(set["--PatchMatch.refine"], "spherical");
  EXPECT_EQ(set["--PatchMatch.em"], "on");
  EXPECT_EQ(set["--PatchMatch.weight_pc"], "0.2");
  EXPECT_EQ(set["--PatchMatch.geom_parts"], "baseline");
  EXPECT_EQ(set.count("--PatchMatch.weight_ms"), 0u);  // same as the default
  EXPECT_EQ(set.size(), flags.size());                  // no field twice
  try {
    MethodOptions("colmap");
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("--method 'colmap': expected acmmp | sdmvs"), std::string::npos)
        << e.what();
  }
}

std::string Slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

// The --verbose banner (printed before the missing workspace is read) shows the options in
// force.
std::string Banner(const std::string& args, const std::string& dir, int* code) {
  const std::string out = dir + "/out.txt";
  *code = test::RunCommand("(cd '" + dir + "' && '" + test::BinaryPath("sdmvs") + "' " + args +
                               " --verbose >'" + out + "' 2>/dev/null)",
                           nullptr);
  return Slurp(out);
}

bool Has(const std::string& banner, const std::string& line) {
  return banner.find("  " + line + "\n") != std::string::npos;
}

TEST(MethodCli, MethodSetsTheSwitchesAndExplicitFlagsWin) {
  SDMVS_SKIP_IF_MISSING(!fs::exists(test::BinaryPath("sdmvs")), "sdmvs is not built");
  const std::string dir = test::TempDir();
  int code = 0;
  std::string b = Banner("run ws --method sdmvs --preset fast --PatchMatch.refine acmmp", dir, &code);
  EXPECT_EQ(code, 1);  // options fine, workspace missing
  EXPECT_TRUE(Has(b, "method = sdmvs")) << b;
  EXPECT_TRUE(Has(b, "cost_patch = deformed")) << b;
  EXPECT_TRUE(Has(b, "prop_scales = 3")) << b;
  EXPECT_TRUE(Has(b, "refine = acmmp")) << b;          // the explicit flag beats the method
  EXPECT_TRUE(Has(b, "max_image_size = 640")) << b;    // the preset still sets what it alone sets
  // From a config file too.
  std::ofstream(dir + "/c.ini") << "[general]\nmethod = sdmvs\n";
  b = Banner("depth ws --config c.ini", dir, &code);
  EXPECT_TRUE(Has(b, "em = on")) << b;
  b = Banner("run ws", dir, &code);
  EXPECT_TRUE(Has(b, "method = acmmp")) << b;
  EXPECT_TRUE(Has(b, "cost_patch = square")) << b;
  Banner("run ws --method colmap", dir, &code);
  EXPECT_EQ(code, 2);
}

}  // namespace
}  // namespace sdmvs
