// The INI reader behind --config: sections, comments, quotes, and errors with file and line.
#include <gtest/gtest.h>

#include <fstream>

#include "sdmvs/core/error.h"
#include "sdmvs/util/ini_file.h"
#include "test_support.h"

namespace sdmvs {
namespace {

std::string ErrorOf(const std::string& text) {
  try {
    ParseIni(text, "x.ini");
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

TEST(IniFile, SectionsKeysAndComments) {
  const auto entries = ParseIni(
      "# a comment\n"
      "max_image_size = 640   # trailing comment\n"
      "\n"
      "[PatchMatch]\n"
      "  window_radius=7\n"
      "refine = none ; other comment style\n"
      "[ Fusion ]\n"
      "input_type = \"photometric\"\n"
      "image_path = 'a b/c#d'\n"
      "empty =\n",
      "x.ini");
  ASSERT_EQ(entries.size(), 6u);
  EXPECT_EQ(entries[0].section, "");
  EXPECT_EQ(entries[0].key, "max_image_size");
  EXPECT_EQ(entries[0].value, "640");
  EXPECT_EQ(entries[0].line, 2);
  EXPECT_EQ(entries[1].section, "PatchMatch");
  EXPECT_EQ(entries[1].key, "window_radius");
  EXPECT_EQ(entries[1].value, "7");
  EXPECT_EQ(entries[1].line, 5);
  EXPECT_EQ(entries[2].value, "none");
  EXPECT_EQ(entries[3].section, "Fusion");
  EXPECT_EQ(entries[3].value, "photometric");
  EXPECT_EQ(entries[4].value, "a b/c#d");  // '#' not after white space is not a comment
  EXPECT_EQ(entries[5].key, "empty");
  EXPECT_EQ(entries[5].value, "");
  EXPECT_EQ(entries[5].line, 10);
}

TEST(IniFile, ErrorsNameFileAndLine) {
  EXPECT_EQ(ErrorOf("a = 1\nno equals sign\n"),
            "x.ini:2: expected 'key = value' or '[section]', found 'no equals sign'");
  EXPECT_EQ(ErrorOf("\n\n[PatchMatch\n"),
            "x.ini:3: section header '[PatchMatch' lacks its closing ']'");
  EXPECT_EQ(ErrorOf("= 3\n"), "x.ini:1: missing key before '='");
  EXPECT_EQ(ErrorOf("[]\n"), "x.ini:1: empty section name '[]'");
  EXPECT_EQ(ErrorOf("a b = 3\n"), "x.ini:1: key 'a b' has a bad character ' '");
}

TEST(IniFile, ReadsFilesAndReportsMissingOnes) {
  const std::string dir = test::TempDir();
  const std::string path = dir + "/c.ini";
  {
    std::ofstream out(path, std::ios::binary);
    out << "\xEF\xBB\xBF[general]\r\nseed = 3\r\n";  // BOM and CRLF, as Windows editors write
  }
  const auto entries = ReadIniFile(path);
  ASSERT_EQ(entries.size(), 1u);
  EXPECT_EQ(entries[0].section, "general");
  EXPECT_EQ(entries[0].key, "seed");
  EXPECT_EQ(entries[0].value, "3");
  EXPECT_THROW(ReadIniFile(dir + "/missing.ini"), Error);
}

}  // namespace
}  // namespace sdmvs
