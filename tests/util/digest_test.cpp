// Digest records (sdmvs/util/digest.h): the text round trip, what a difference says, that a
// damaged record is not trusted, and that an options group is covered field by field through
// its visitor.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "sdmvs/core/error.h"
#include "sdmvs/mvs/depth/patch_match_options.h"
#include "sdmvs/util/digest.h"
#include "test_support.h"

namespace sdmvs {
namespace {

TEST(Digest, Fnv1a64OfKnownStrings) {
  // The published FNV-1a 64 test values.
  EXPECT_EQ(Hex64(Fnv1a64("")), "cbf29ce484222325");
  EXPECT_EQ(Hex64(Fnv1a64("a")), "af63dc4c8601ec8c");
  EXPECT_EQ(Hex64(Fnv1a64("foobar")), "85944171f73967e8");
}

TEST(Digest, RecordRoundTripAndDifferences) {
  DigestRecord a;
  a.Add("output", "fused.ply");
  a.Add("Fusion.min_consistent", "2");
  a.Add("note", "two\nlines");  // kept on one line
  DigestRecord parsed;
  ASSERT_TRUE(DigestRecord::Parse(a.Text(), &parsed)) << a.Text();
  EXPECT_EQ(parsed.Digest(), a.Digest());
  EXPECT_EQ(a.DifferenceFrom(parsed), "");

  DigestRecord b;
  b.Add("output", "fused.ply");
  b.Add("Fusion.min_consistent", "3");
  b.Add("note", "two lines");
  EXPECT_NE(b.Digest(), a.Digest());
  EXPECT_EQ(b.DifferenceFrom(a), "Fusion.min_consistent 2 -> 3");
  DigestRecord c = b;
  c.Add("Fusion.max_depth_diff", "0.01");
  EXPECT_EQ(c.DifferenceFrom(b), "Fusion.max_depth_diff (new)");
  EXPECT_EQ(b.DifferenceFrom(c), "Fusion.max_depth_diff (gone)");

  // A record whose lines were edited no longer matches its digest line: not trusted.
  std::string text = a.Text();
  text.replace(text.find("= 2"), 3, "= 5");
  EXPECT_FALSE(DigestRecord::Parse(text, &parsed));
  EXPECT_FALSE(DigestRecord::Parse("output = x\n", &parsed)) << "no digest line";
}

TEST(Digest, RecordsNextToOutputs) {
  const std::string dir = test::TempDir();
  const std::string output = dir + "/mesh.ply";
  std::ofstream(output) << "mesh";
  DigestRecord record;
  record.Add("output", "mesh");
  std::string why;
  EXPECT_FALSE(DigestMatches(output, record, &why));
  EXPECT_EQ(why, "no digest record");
  WriteDigestRecord(output, record);
  EXPECT_TRUE(DigestMatches(output, record, &why)) << why;
  EXPECT_EQ(InputDigest(output), record.Digest()) << "an input with a record is named by it";
  RemoveDigestRecord(output);
  EXPECT_FALSE(std::filesystem::exists(DigestPath(output)));
  EXPECT_EQ(InputDigest(output), FileBytesDigest(output)) << "else by its bytes";
  EXPECT_EQ(FileBytesDigest(output), "bytes:" + Hex64(Fnv1a64("mesh")));
  EXPECT_THROW(FileBytesDigest(dir + "/missing"), Error);
}

// Every field the visitor visits is in the record, so a new option is covered without an edit
// here; the excluded ones are not.
TEST(Digest, OptionsComeFromTheirVisitor) {
  PatchMatchOptions options;
  size_t fields = 0;
  VisitPatchMatchOptions(options, [&](const char*, const auto&, const char*) { ++fields; });
  DigestRecord all, some;
  const auto visit = [](const auto& o, auto&& v) { VisitPatchMatchOptions(o, v); };
  all.AddOptions("PatchMatch", options, visit);
  some.AddOptions("PatchMatch", options, visit, {"seed", "window_radius"});
  const auto lines = [](const DigestRecord& r) {
    const std::string text = r.Text();
    return static_cast<size_t>(std::count(text.begin(), text.end(), '\n')) - 1;  // digest line
  };
  EXPECT_EQ(lines(all), fields);
  EXPECT_EQ(lines(some), fields - 2);
  PatchMatchOptions changed = options;
  changed.window_radius = 3;
  DigestRecord other;
  other.AddOptions("PatchMatch", changed, visit);
  EXPECT_EQ(other.DifferenceFrom(all), "PatchMatch.window_radius 5 -> 3");
  DigestRecord same;
  same.AddOptions("PatchMatch", changed, visit, {"seed", "window_radius"});
  EXPECT_EQ(same.DifferenceFrom(some), "");
}

}  // namespace
}  // namespace sdmvs
