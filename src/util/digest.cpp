#include "sdmvs/util/digest.h"

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "sdmvs/core/error.h"
#include "sdmvs/util/atomic_file.h"

namespace sdmvs {

uint64_t Fnv1a64(const char* data, size_t size, uint64_t hash) {
  for (size_t i = 0; i < size; ++i) {
    hash ^= static_cast<unsigned char>(data[i]);
    hash *= 1099511628211ull;
  }
  return hash;
}

std::string Hex64(uint64_t value) {
  char text[17];
  std::snprintf(text, sizeof(text), "%016llx", static_cast<unsigned long long>(value));
  return text;
}

DigestRecord DigestRecord::ForOutput(const std::string& what) {
  DigestRecord record;
  record.Add("output", what);
  record.Add("sdmvs", SDMVS_VERSION);
  return record;
}

void DigestRecord::Add(const std::string& key, const std::string& value) {
  // One line per entry: a line break inside would make a record parse differently.
  std::string clean = value;
  for (char& c : clean) {
    if (c == '\n' || c == '\r') c = ' ';
  }
  lines_.emplace_back(key, clean);
}

std::string DigestRecord::Digest() const {
  uint64_t hash = kFnv1a64Offset;
  for (const auto& [key, value] : lines_) hash = Fnv1a64(key + " = " + value + "\n", hash);
  return Hex64(hash);
}

std::string DigestRecord::Text() const {
  std::string text;
  for (const auto& [key, value] : lines_) text += key + " = " + value + "\n";
  return text + "digest = " + Digest() + "\n";
}

std::string DigestRecord::DifferenceFrom(const DigestRecord& stored) const {
  for (const auto& [key, value] : lines_) {
    bool found = false;
    for (const auto& [stored_key, stored_value] : stored.lines_) {
      if (stored_key != key) continue;
      found = true;
      if (stored_value != value) return key + " " + stored_value + " -> " + value;
      break;
    }
    if (!found) return key + " (new)";
  }
  for (const auto& [stored_key, stored_value] : stored.lines_) {
    bool found = false;
    for (const auto& line : lines_) found = found || line.first == stored_key;
    if (!found) return stored_key + " (gone)";
  }
  // Same entries in another order (or repeated keys with other values).
  return Digest() == stored.Digest() ? std::string() : std::string("inputs in another order");
}

bool DigestRecord::Parse(const std::string& text, DigestRecord* record) {
  DigestRecord parsed;
  std::istringstream lines(text);
  std::string line, digest;
  while (std::getline(lines, line)) {
    const size_t eq = line.find(" = ");
    if (eq == std::string::npos) return false;
    const std::string key = line.substr(0, eq), value = line.substr(eq + 3);
    if (key == "digest") {
      digest = value;
      break;
    }
    parsed.lines_.emplace_back(key, value);
  }
  if (digest.empty() || digest != parsed.Digest()) return false;
  *record = std::move(parsed);
  return true;
}

std::string DigestPath(const std::string& output) { return output + ".digest"; }

bool ReadDigestRecord(const std::string& output, DigestRecord* record) {
  std::ifstream in(DigestPath(output), std::ios::binary);
  if (!in) return false;
  std::ostringstream text;
  text << in.rdbuf();
  return DigestRecord::Parse(text.str(), record);
}

void WriteDigestRecord(const std::string& output, const DigestRecord& record) {
  const std::string text = record.Text();
  WriteFileAtomically(DigestPath(output), [&](std::ostream& out) { out << text; });
}

void RemoveDigestRecord(const std::string& output) {
  std::error_code ec;
  std::filesystem::remove(DigestPath(output), ec);
  if (ec) throw Error("cannot remove '" + DigestPath(output) + "': " + ec.message());
}

bool DigestMatches(const std::string& output, const DigestRecord& expected, std::string* why) {
  DigestRecord stored;
  if (!ReadDigestRecord(output, &stored)) {
    if (why != nullptr) *why = "no digest record";
    return false;
  }
  const std::string difference = expected.DifferenceFrom(stored);
  if (why != nullptr) *why = difference;
  return difference.empty();
}

std::string FileBytesDigest(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error("cannot read '" + path + "': " + std::strerror(errno));
  uint64_t hash = kFnv1a64Offset;
  std::vector<char> buffer(1 << 20);
  while (in) {
    in.read(buffer.data(), static_cast<std::streamsize>(buffer.size()));
    hash = Fnv1a64(buffer.data(), static_cast<size_t>(in.gcount()), hash);
  }
  if (in.bad()) throw Error("cannot read '" + path + "': read failed");
  return "bytes:" + Hex64(hash);
}

std::string InputDigest(const std::string& path) {
  DigestRecord record;
  if (ReadDigestRecord(path, &record)) return record.Digest();
  return FileBytesDigest(path);
}

}  // namespace sdmvs
