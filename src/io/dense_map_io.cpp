#include "sdmvs/io/dense_map_io.h"

#include <filesystem>
#include <fstream>

#include "sdmvs/core/error.h"
#include "sdmvs/util/atomic_file.h"
#include "util/binary_io.h"

namespace sdmvs {
namespace {

// Largest accepted side and channel count: far above any real image, low enough that
// W * H * C * 4 cannot overflow and a corrupt header cannot ask for absurd memory.
constexpr uint64_t kMaxSide = 1u << 20;
constexpr uint64_t kMaxChannels = 1024;
constexpr size_t kMaxHeaderBytes = 64;

struct DenseHeader {
  uint64_t width = 0, height = 0, channels = 0;
  size_t header_bytes = 0;
  uint64_t DataBytes() const { return width * height * channels * sizeof(float); }
};

// Parses "W&H&C&" from the first bytes of a file. Returns an empty string on success, else
// the reason.
std::string ParseHeader(const std::string& head, DenseHeader* header) {
  uint64_t fields[3];
  size_t pos = 0;
  static const char* kNames[3] = {"width", "height", "channels"};
  for (int f = 0; f < 3; ++f) {
    uint64_t value = 0;
    size_t digits = 0;
    while (pos < head.size() && head[pos] >= '0' && head[pos] <= '9') {
      if (++digits > 9) return std::string("header ") + kNames[f] + " has too many digits";
      value = value * 10 + static_cast<uint64_t>(head[pos] - '0');
      ++pos;
    }
    if (digits == 0) {
      return "header is not 'W&H&C&' (expected digits for " + std::string(kNames[f]) +
             " at byte " + std::to_string(pos) + ")";
    }
    if (pos >= head.size() || head[pos] != '&') {
      return "header is not 'W&H&C&' (expected '&' after " + std::string(kNames[f]) +
             " at byte " + std::to_string(pos) + ")";
    }
    ++pos;
    fields[f] = value;
  }
  if (fields[0] == 0 || fields[1] == 0 || fields[2] == 0) {
    return "header size " + std::to_string(fields[0]) + "x" + std::to_string(fields[1]) + "x" +
           std::to_string(fields[2]) + " is not positive";
  }
  if (fields[0] > kMaxSide || fields[1] > kMaxSide || fields[2] > kMaxChannels) {
    return "header size " + std::to_string(fields[0]) + "x" + std::to_string(fields[1]) + "x" +
           std::to_string(fields[2]) + " is implausibly large";
  }
  header->width = fields[0];
  header->height = fields[1];
  header->channels = fields[2];
  header->header_bytes = pos;
  return "";
}

// Reads and checks the header and the stream length (the stream is left at the start of the
// data); returns "" or the reason it is invalid.
std::string InspectStream(std::istream& in, DenseHeader* header) {
  in.seekg(0, std::ios::end);
  const std::streamoff end = in.tellg();
  if (!in || end < 0) return "cannot get the file size";
  const uint64_t file_size = static_cast<uint64_t>(end);
  in.seekg(0, std::ios::beg);
  std::string head(kMaxHeaderBytes, '\0');
  in.read(head.data(), static_cast<std::streamsize>(head.size()));
  head.resize(static_cast<size_t>(in.gcount()));
  in.clear();  // a file shorter than kMaxHeaderBytes sets eof, which is not an error here
  const std::string why = ParseHeader(head, header);
  if (!why.empty()) return why;
  const uint64_t expected = header->header_bytes + header->DataBytes();
  if (file_size != expected) {
    return "file has " + std::to_string(file_size) + " bytes but its header " +
           head.substr(0, header->header_bytes) + " needs " + std::to_string(expected);
  }
  in.seekg(static_cast<std::streamoff>(header->header_bytes), std::ios::beg);
  if (!in) return "cannot seek to the data";
  return "";
}

// Opens `path` for InspectStream; returns "" or the reason it cannot be opened.
std::string OpenFile(const std::string& path, std::ifstream* in) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) {
    return std::filesystem::exists(path, ec) ? "not a regular file" : "no such file";
  }
  in->open(path, std::ios::binary);
  if (!*in) return "cannot open the file";
  return "";
}

}  // namespace

DenseMap ReadDenseMap(const std::string& path) {
  std::ifstream in;
  const std::string why = OpenFile(path, &in);
  if (!why.empty()) throw Error("cannot read dense map '" + path + "': " + why);
  return ReadDenseMap(in, path);
}

DenseMap ReadDenseMap(std::istream& in, const std::string& name) {
  DenseHeader header;
  const std::string why = InspectStream(in, &header);
  if (!why.empty()) throw Error("cannot read dense map '" + name + "': " + why);
  // The header's size was checked against the stream length, so this allocation is bounded
  // by the input's size.
  DenseMap map(static_cast<int>(header.width), static_cast<int>(header.height),
               static_cast<int>(header.channels));
  in.read(reinterpret_cast<char*>(map.data.data()), static_cast<std::streamsize>(header.DataBytes()));
  if (!in || static_cast<uint64_t>(in.gcount()) != header.DataBytes()) {
    throw Error("cannot read dense map '" + name + "': the data could not be read completely");
  }
  for (float& v : map.data) v = binary::SwapToLittleEndian(v);
  return map;
}

void WriteDenseMap(const std::string& path, const DenseMap& map) {
  Require(map.width > 0 && map.height > 0 && map.channels > 0 &&
              map.data.size() == static_cast<size_t>(map.width) * map.height * map.channels,
          "cannot write dense map '" + path + "': size " + std::to_string(map.width) + "x" +
              std::to_string(map.height) + "x" + std::to_string(map.channels) +
              " does not match its " + std::to_string(map.data.size()) + " values");
  WriteFileAtomically(path, [&](std::ostream& out) {
    out << map.width << '&' << map.height << '&' << map.channels << '&';
#if defined(__BYTE_ORDER__) && __BYTE_ORDER__ == __ORDER_BIG_ENDIAN__
    std::string bytes;
    bytes.reserve(map.data.size() * sizeof(float));
    for (float v : map.data) binary::Append(&bytes, v);
    out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
#else
    out.write(reinterpret_cast<const char*>(map.data.data()),
              static_cast<std::streamsize>(map.data.size() * sizeof(float)));
#endif
  });
}

bool IsValidDenseMap(const std::string& path) {
  std::ifstream in;
  DenseHeader header;
  return OpenFile(path, &in).empty() && InspectStream(in, &header).empty();
}

bool IsValidDenseMap(const std::string& path, int width, int height, int channels) {
  std::ifstream in;
  DenseHeader header;
  return OpenFile(path, &in).empty() && InspectStream(in, &header).empty() &&
         header.width == static_cast<uint64_t>(width) &&
         header.height == static_cast<uint64_t>(height) &&
         header.channels == static_cast<uint64_t>(channels);
}

}  // namespace sdmvs
