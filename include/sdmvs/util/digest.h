// Digests of what an output was made from (DESIGN §5: "every output carries a digest of the
// inputs and options it depends on; resume skips only matching work").
//
// A DigestRecord lists, as "key = value" lines, every input and option an output depends on;
// its digest is the 64-bit FNV-1a of those lines. The record is stored next to the output in
// "<output>.digest" and written after the output itself, so a record names a complete output.
// Resume rebuilds the record the current run would write and compares: equal lines mean the
// output is what this run would make; the first differing line says why it is not. Records
// name their inputs by digest, so a change anywhere upstream reaches every output below it.
#pragma once
#include <cstdint>
#include <cstdio>
#include <initializer_list>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

namespace sdmvs {

// 64-bit FNV-1a of `size` bytes at `data`, continuing from `hash` (chain calls to hash several
// fields).
inline constexpr uint64_t kFnv1a64Offset = 14695981039346656037ull;
uint64_t Fnv1a64(const char* data, size_t size, uint64_t hash = kFnv1a64Offset);
inline uint64_t Fnv1a64(const std::string& data, uint64_t hash = kFnv1a64Offset) {
  return Fnv1a64(data.data(), data.size(), hash);
}
// 16 lower-case hex digits.
std::string Hex64(uint64_t value);

// An option's or a number's text in a record: shortest exact form for floating point
// (%.9g / %.17g), true/false for bools.
template <typename T>
std::string DigestValue(const T& value) {
  if constexpr (std::is_same_v<T, bool>) {
    return value ? "true" : "false";
  } else if constexpr (std::is_same_v<T, float> || std::is_same_v<T, double>) {
    char text[40];
    std::snprintf(text, sizeof(text), std::is_same_v<T, float> ? "%.9g" : "%.17g",
                  static_cast<double>(value));
    return text;
  } else if constexpr (std::is_arithmetic_v<T>) {
    return std::to_string(value);
  } else {
    return std::string(value);
  }
}

class DigestRecord {
 public:
  // A record that starts with "output = <what>" and "sdmvs = <version>": another version may
  // compute the same output differently.
  static DigestRecord ForOutput(const std::string& what);

  void Add(const std::string& key, const std::string& value);
  // "<prefix>.<name> = value" for every field visit_fields(options, visitor) visits, except the
  // names in `excluded` (options that cannot change the output: say why where they are listed).
  // Visiting keeps a new option covered without anyone remembering to add it here.
  template <typename Options, typename Visit>
  void AddOptions(const std::string& prefix, const Options& options, Visit visit_fields,
                  std::initializer_list<const char*> excluded = {}) {
    visit_fields(options, [&](const char* name, const auto& value, const char*) {
      for (const char* skip : excluded) {
        if (std::string(skip) == name) return;
      }
      Add(prefix + "." + name, DigestValue(value));
    });
  }

  std::string Digest() const;  // Hex64 of the lines' FNV-1a
  std::string Text() const;    // the lines, then "digest = <Digest()>"
  // "" when `stored` has the same lines; else the first difference, for a message:
  // "PatchMatch.window_radius 5 -> 3", "Fusion.min_consistent (new)", ...
  std::string DifferenceFrom(const DigestRecord& stored) const;
  bool empty() const { return lines_.empty(); }

  // Parses Text(); false when malformed or when its digest line does not match its lines.
  static bool Parse(const std::string& text, DigestRecord* record);

 private:
  std::vector<std::pair<std::string, std::string>> lines_;
};

// "<output>.digest".
std::string DigestPath(const std::string& output);
// Reads the record of `output`; false when there is none or it is damaged.
bool ReadDigestRecord(const std::string& output, DigestRecord* record);
// Writes the record of `output` (atomic). Write it after the output.
void WriteDigestRecord(const std::string& output, const DigestRecord& record);
// Removes the record of `output` (before the output is rewritten: an interrupted rewrite must
// not leave the old record beside a new output).
void RemoveDigestRecord(const std::string& output);
// True when `output` has a record equal to `expected`; else false and *why (if not null) says
// what differs ("no digest record", "PatchMatch.window_radius 5 -> 3").
bool DigestMatches(const std::string& output, const DigestRecord& expected, std::string* why);

// "bytes:<hex>" of the file's content; throws Error naming `path` when it cannot be read.
std::string FileBytesDigest(const std::string& path);
// The digest of a file used as an input: its record's digest where sdmvs wrote one, else
// FileBytesDigest (a file from elsewhere, e.g. maps another tool wrote).
std::string InputDigest(const std::string& path);

}  // namespace sdmvs
