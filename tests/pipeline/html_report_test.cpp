// report.html of `sdmvs run`: one self-contained file with every view's previews and the
// renderings of the cloud. Its structure is checked directly; where Chromium is installed
// (Debian: apt-get install chromium; CI installs it) the page is loaded headless, and the
// page's own load check (data-images, data-images-loaded, data-errors on <body>) must report
// every picture decoded and no error, and every view must be in the rendered DOM.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>

#include "test_support.h"

namespace fs = std::filesystem;

namespace sdmvs {
namespace {

size_t Count(const std::string& text, const std::string& what) {
  size_t count = 0;
  for (size_t at = text.find(what); at != std::string::npos; at = text.find(what, at + what.size())) {
    ++count;
  }
  return count;
}

bool ChromiumInstalled() {
  std::string output;
  return test::RunCommand("chromium --version", &output) == 0 &&
         output.find("Chromium") != std::string::npos;
}

// Headless Chromium without a sandbox (tests may run as root), a GPU, a network or a profile.
std::string Chromium(const std::string& profile, const std::string& arguments) {
  return "chromium --headless --no-sandbox --disable-gpu --disable-background-networking "
         "--disable-component-update --disable-sync --no-first-run --user-data-dir='" +
         profile + "' " + arguments;
}

TEST(HtmlReport, EveryViewIsThereAndChromiumLoadsThePage) {
  SDMVS_SKIP_IF_MISSING(!fs::exists(test::BinaryPath("sdmvs")), "sdmvs is not built");
  SDMVS_SKIP_IF_MISSING(test::TestDevices().empty(), "no OpenCL device");
  const std::string dir = test::TempDir();
  test::WriteTinySyntheticScene(dir, "ws", 4, 96, 72);
  std::string output;
  ASSERT_EQ(test::RunCommand("cd '" + dir + "' && '" + test::BinaryPath("sdmvs") +
                                 "' run ws --output_path out --PatchMatch.num_iterations 1"
                                 " --PatchMatch.num_geom_passes 1 --PatchMatch.num_geom_iterations 1"
                                 " --Fusion.min_consistent 1 --mesh false",
                             &output),
            0)
      << output;
  const std::string path = dir + "/out/report.html";
  const std::string html = test::ReadFileText(path);
  ASSERT_FALSE(html.empty()) << output;

  // Self-contained: every picture a data: URI, nothing fetched from elsewhere.
  EXPECT_EQ(Count(html, "src=\"http"), 0u);
  EXPECT_EQ(Count(html, "href=\""), 0u);
  // Per view a row with the image, depth and normal previews and the share with a depth; the
  // cloud from 3 of the 4 cameras (first, middle, last).
  EXPECT_EQ(Count(html, "<tr class=\"view\""), 4u);
  EXPECT_EQ(Count(html, "% of pixels with a depth"), 4u);
  EXPECT_EQ(Count(html, "<figure class=\"render\""), 3u);
  const size_t images = Count(html, "src=\"data:image/png;base64,");
  EXPECT_EQ(images, 4u * 3u + 3u);
  for (int i = 0; i < 4; ++i) {
    EXPECT_NE(html.find("data-view=\"view_0" + std::to_string(i) + ".png\""), std::string::npos) << i;
  }
  EXPECT_NE(html.find("[PatchMatch]"), std::string::npos);  // the settings
  EXPECT_NE(html.find("<th>seconds</th>"), std::string::npos);  // the timings

  SDMVS_SKIP_IF_MISSING(!ChromiumInstalled(), "chromium is not installed (apt-get install chromium)");
  const std::string url = "file://" + fs::absolute(path).string();
  ASSERT_EQ(test::RunCommand(Chromium(dir + "/profile-dom", "--virtual-time-budget=5000 --dump-dom '" +
                                                                url + "' > '" + dir + "/dom.html'"),
                             &output),
            0)
      << output;
  const std::string dom = test::ReadFileText(dir + "/dom.html");
  std::smatch body;
  ASSERT_TRUE(std::regex_search(dom, body, std::regex("<body[^>]*>"))) << dom.substr(0, 2000);
  const std::string tag = body.str();
  const std::string all = std::to_string(images);
  EXPECT_NE(tag.find("data-images=\"" + all + "\""), std::string::npos) << tag;
  EXPECT_NE(tag.find("data-images-loaded=\"" + all + "\""), std::string::npos) << tag;
  EXPECT_NE(tag.find("data-errors=\"0\""), std::string::npos) << tag;
  for (int i = 0; i < 4; ++i) {
    EXPECT_NE(dom.find("data-view=\"view_0" + std::to_string(i) + ".png\""), std::string::npos) << i;
  }
  // A screenshot, for a person to look at (build tree, next to the run).
  ASSERT_EQ(test::RunCommand(Chromium(dir + "/profile-shot", "--window-size=1200,1600 --screenshot='" +
                                                                 dir + "/report.png' '" + url + "'"),
                             &output),
            0)
      << output;
  EXPECT_GT(fs::file_size(dir + "/report.png"), 10000u);
}

}  // namespace
}  // namespace sdmvs
