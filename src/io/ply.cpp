#include "sdmvs/io/ply.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <sstream>

#include "sdmvs/core/error.h"
#include "sdmvs/util/atomic_file.h"
#include "util/binary_io.h"
#include "util/text_parse.h"

namespace sdmvs {
namespace {

// --- writer ------------------------------------------------------------------------------

void CheckCloud(const std::string& path, const PointCloud& cloud) {
  const size_t n = cloud.points.size();
  auto check = [&](size_t size, const char* what) {
    Require(size == 0 || size == n, "cannot write '" + path + "': " + std::to_string(size) +
                                        " " + what + " for " + std::to_string(n) + " points");
  };
  check(cloud.normals.size(), "normals");
  check(cloud.colors.size(), "colours");
  check(cloud.visibility.size(), "visibility lists");
}

std::string EncodePly(const PointCloud& cloud) {
  const size_t n = cloud.points.size();
  const bool normals = !cloud.normals.empty();
  const bool colors = !cloud.colors.empty();
  std::ostringstream header;
  header << "ply\nformat binary_little_endian 1.0\nelement vertex " << n << "\n"
         << "property float x\nproperty float y\nproperty float z\n";
  if (normals) header << "property float nx\nproperty float ny\nproperty float nz\n";
  if (colors) header << "property uchar red\nproperty uchar green\nproperty uchar blue\n";
  header << "end_header\n";
  std::string bytes = header.str();
  bytes.reserve(bytes.size() + n * (12 + (normals ? 12 : 0) + (colors ? 3 : 0)));
  for (size_t i = 0; i < n; ++i) {
    for (int k = 0; k < 3; ++k) binary::Append<float>(&bytes, cloud.points[i][k]);
    if (normals) {
      for (int k = 0; k < 3; ++k) binary::Append<float>(&bytes, cloud.normals[i][k]);
    }
    if (colors) {
      for (int k = 0; k < 3; ++k) binary::Append<uint8_t>(&bytes, cloud.colors[i][k]);
    }
  }
  return bytes;
}

std::string EncodeVisibility(const PointCloud& cloud) {
  std::string bytes;
  binary::Append<uint64_t>(&bytes, cloud.visibility.size());
  for (const auto& views : cloud.visibility) {
    binary::Append<uint32_t>(&bytes, static_cast<uint32_t>(views.size()));
    for (uint32_t v : views) binary::Append<uint32_t>(&bytes, v);
  }
  return bytes;
}

void WriteBytes(const std::string& path, const std::string& bytes) {
  WriteFileAtomically(path, [&](std::ostream& out) {
    out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  });
}

// --- reader ------------------------------------------------------------------------------

enum class PlyType { kInt8, kUint8, kInt16, kUint16, kInt32, kUint32, kFloat32, kFloat64 };

bool ParseType(const std::string& name, PlyType* type) {
  static const struct {
    const char* name;
    PlyType type;
  } kTypes[] = {{"char", PlyType::kInt8},     {"int8", PlyType::kInt8},
                {"uchar", PlyType::kUint8},   {"uint8", PlyType::kUint8},
                {"short", PlyType::kInt16},   {"int16", PlyType::kInt16},
                {"ushort", PlyType::kUint16}, {"uint16", PlyType::kUint16},
                {"int", PlyType::kInt32},     {"int32", PlyType::kInt32},
                {"uint", PlyType::kUint32},   {"uint32", PlyType::kUint32},
                {"float", PlyType::kFloat32}, {"float32", PlyType::kFloat32},
                {"double", PlyType::kFloat64}, {"float64", PlyType::kFloat64}};
  for (const auto& t : kTypes) {
    if (name == t.name) {
      *type = t.type;
      return true;
    }
  }
  return false;
}

size_t TypeSize(PlyType type) {
  switch (type) {
    case PlyType::kInt8:
    case PlyType::kUint8: return 1;
    case PlyType::kInt16:
    case PlyType::kUint16: return 2;
    case PlyType::kInt32:
    case PlyType::kUint32:
    case PlyType::kFloat32: return 4;
    case PlyType::kFloat64: return 8;
  }
  return 0;
}

struct PlyProperty {
  std::string name;
  PlyType type = PlyType::kFloat32;
  bool is_list = false;
  PlyType count_type = PlyType::kUint8;
};

struct PlyElement {
  std::string name;
  uint64_t count = 0;
  std::vector<PlyProperty> properties;
};

enum class PlyFormat { kAscii, kBinaryLittleEndian, kBinaryBigEndian };

struct PlyHeader {
  PlyFormat format = PlyFormat::kAscii;
  std::vector<PlyElement> elements;
  size_t data_offset = 0;
};

PlyHeader ParseHeader(const std::string& bytes, const std::string& path) {
  PlyHeader header;
  size_t pos = 0;
  int line_number = 0;
  bool have_format = false;
  auto fail = [&](const std::string& why) {
    throw Error("cannot read PLY '" + path + "': header line " + std::to_string(line_number) +
                ": " + why);
  };
  while (true) {
    const size_t end = bytes.find('\n', pos);
    if (end == std::string::npos || line_number > 10000) {
      ++line_number;
      fail("no end_header");
    }
    const std::string line = text::Trim(bytes.substr(pos, end - pos));
    pos = end + 1;
    ++line_number;
    const std::vector<std::string> tok = text::Tokenize(line);
    if (line_number == 1) {
      if (line != "ply") fail("the file does not start with 'ply'");
      continue;
    }
    if (tok.empty() || tok[0] == "comment" || tok[0] == "obj_info") continue;
    if (tok[0] == "end_header") break;
    if (tok[0] == "format") {
      if (tok.size() != 3) fail("malformed format line");
      if (tok[1] == "ascii") {
        header.format = PlyFormat::kAscii;
      } else if (tok[1] == "binary_little_endian") {
        header.format = PlyFormat::kBinaryLittleEndian;
      } else if (tok[1] == "binary_big_endian") {
        header.format = PlyFormat::kBinaryBigEndian;
      } else {
        fail("unknown format '" + tok[1] + "'");
      }
      have_format = true;
    } else if (tok[0] == "element") {
      int64_t count = 0;
      if (tok.size() != 3 || !text::ParseInt64(tok[2], &count) || count < 0) {
        fail("malformed element line '" + line + "'");
      }
      PlyElement element;
      element.name = tok[1];
      element.count = static_cast<uint64_t>(count);
      header.elements.push_back(element);
    } else if (tok[0] == "property") {
      if (header.elements.empty()) fail("property before any element");
      PlyProperty property;
      if (tok.size() == 5 && tok[1] == "list") {
        property.is_list = true;
        if (!ParseType(tok[2], &property.count_type) || !ParseType(tok[3], &property.type)) {
          fail("unknown type in '" + line + "'");
        }
        if (property.count_type == PlyType::kFloat32 || property.count_type == PlyType::kFloat64) {
          fail("list count type must be an integer in '" + line + "'");
        }
        property.name = tok[4];
      } else if (tok.size() == 3) {
        if (!ParseType(tok[1], &property.type)) fail("unknown type '" + tok[1] + "'");
        property.name = tok[2];
      } else {
        fail("malformed property line '" + line + "'");
      }
      header.elements.back().properties.push_back(property);
    } else {
      fail("unexpected '" + tok[0] + "'");
    }
  }
  if (!have_format) fail("no format line");
  header.data_offset = pos;
  return header;
}

// Where each vertex property goes in the cloud.
struct VertexSlots {
  int x = -1, y = -1, z = -1, nx = -1, ny = -1, nz = -1, r = -1, g = -1, b = -1;
  PlyType color_type = PlyType::kUint8;
};

VertexSlots FindSlots(const PlyElement& vertex, const std::string& path) {
  VertexSlots s;
  for (size_t i = 0; i < vertex.properties.size(); ++i) {
    const PlyProperty& p = vertex.properties[i];
    if (p.is_list) continue;
    const int k = static_cast<int>(i);
    const std::string& n = p.name;
    if (n == "x") s.x = k;
    else if (n == "y") s.y = k;
    else if (n == "z") s.z = k;
    else if (n == "nx") s.nx = k;
    else if (n == "ny") s.ny = k;
    else if (n == "nz") s.nz = k;
    else if (n == "red" || n == "r" || n == "diffuse_red") s.r = k;
    else if (n == "green" || n == "g" || n == "diffuse_green") s.g = k;
    else if (n == "blue" || n == "b" || n == "diffuse_blue") s.b = k;
  }
  if (s.x < 0 || s.y < 0 || s.z < 0) {
    throw Error("cannot read PLY '" + path + "': the vertex element has no x, y, z properties");
  }
  if (s.r >= 0 && s.g >= 0 && s.b >= 0) s.color_type = vertex.properties[s.r].type;
  return s;
}

uint8_t ColorByte(double v, PlyType type) {
  // Float colours are 0..1 by convention; integer colours wider than a byte are 0..65535.
  double scaled = v;
  if (type == PlyType::kFloat32 || type == PlyType::kFloat64) scaled = v * 255.0;
  else if (type == PlyType::kUint16 || type == PlyType::kInt16) scaled = v / 257.0;
  if (!(scaled >= 0)) scaled = 0;
  return static_cast<uint8_t>(std::lround(std::min(scaled, 255.0)));
}

void StoreVertex(const std::vector<double>& values, const VertexSlots& s, PointCloud* cloud) {
  cloud->points.emplace_back(values[s.x], values[s.y], values[s.z]);
  if (s.nx >= 0 && s.ny >= 0 && s.nz >= 0) {
    cloud->normals.emplace_back(values[s.nx], values[s.ny], values[s.nz]);
  }
  if (s.r >= 0 && s.g >= 0 && s.b >= 0) {
    cloud->colors.push_back({ColorByte(values[s.r], s.color_type),
                             ColorByte(values[s.g], s.color_type),
                             ColorByte(values[s.b], s.color_type)});
  }
}

template <typename T>
T LoadRaw(const char* p, bool big_endian) {
  unsigned char bytes[sizeof(T)];
  std::memcpy(bytes, p, sizeof(T));
  const bool host_big = binary::SwapToLittleEndian<uint16_t>(1) != 1;
  if (big_endian != host_big) std::reverse(bytes, bytes + sizeof(T));
  T v;
  std::memcpy(&v, bytes, sizeof(T));
  return v;
}

double LoadValue(const char* p, PlyType type, bool big_endian) {
  switch (type) {
    case PlyType::kInt8: return static_cast<int8_t>(*p);
    case PlyType::kUint8: return static_cast<uint8_t>(*p);
    case PlyType::kInt16: return LoadRaw<int16_t>(p, big_endian);
    case PlyType::kUint16: return LoadRaw<uint16_t>(p, big_endian);
    case PlyType::kInt32: return LoadRaw<int32_t>(p, big_endian);
    case PlyType::kUint32: return LoadRaw<uint32_t>(p, big_endian);
    case PlyType::kFloat32: return LoadRaw<float>(p, big_endian);
    case PlyType::kFloat64: return LoadRaw<double>(p, big_endian);
  }
  return 0;
}

void ReadBinaryBody(const std::string& bytes, const PlyHeader& header, const std::string& path,
                    PointCloud* cloud) {
  const bool big_endian = header.format == PlyFormat::kBinaryBigEndian;
  size_t pos = header.data_offset;
  auto need = [&](size_t n, const std::string& what) {
    if (bytes.size() - pos < n) {
      throw Error("cannot read PLY '" + path + "': truncated at byte " + std::to_string(pos) +
                  " (" + what + ")");
    }
  };
  for (const PlyElement& element : header.elements) {
    const bool is_vertex = element.name == "vertex";
    VertexSlots slots;
    if (is_vertex) slots = FindSlots(element, path);
    // An element without properties has nothing to read, however large its count (looping
    // over a count taken from the file would hang).
    if (element.properties.empty()) continue;
    // The smallest record (lists empty) bounds the count by the bytes left, so that neither the
    // reserve below nor the loop trusts a count the file cannot hold.
    size_t min_record = 0;
    for (const PlyProperty& p : element.properties) {
      min_record += TypeSize(p.is_list ? p.count_type : p.type);
    }
    if (element.count > (bytes.size() - pos) / min_record) {
      throw Error("cannot read PLY '" + path + "': truncated: " + std::to_string(element.count) +
                  " " + element.name + " records of at least " + std::to_string(min_record) +
                  " bytes do not fit in the " + std::to_string(bytes.size() - pos) +
                  " bytes after byte " + std::to_string(pos));
    }
    if (is_vertex) {
      cloud->points.reserve(element.count);
      if (slots.nx >= 0) cloud->normals.reserve(element.count);
      if (slots.r >= 0) cloud->colors.reserve(element.count);
    }
    std::vector<double> values(element.properties.size());
    for (uint64_t i = 0; i < element.count; ++i) {
      for (size_t k = 0; k < element.properties.size(); ++k) {
        const PlyProperty& p = element.properties[k];
        if (p.is_list) {
          const size_t cs = TypeSize(p.count_type);
          need(cs, element.name + " list count");
          const double count = LoadValue(bytes.data() + pos, p.count_type, big_endian);
          pos += cs;
          if (count < 0) {
            throw Error("cannot read PLY '" + path + "': negative list length at byte " +
                        std::to_string(pos - cs));
          }
          const size_t skip = static_cast<size_t>(count) * TypeSize(p.type);
          need(skip, element.name + " list");
          pos += skip;
          values[k] = 0;
        } else {
          const size_t s = TypeSize(p.type);
          need(s, element.name + " " + p.name);
          values[k] = LoadValue(bytes.data() + pos, p.type, big_endian);
          pos += s;
        }
      }
      if (is_vertex) StoreVertex(values, slots, cloud);
    }
  }
}

void ReadAsciiBody(const std::string& bytes, const PlyHeader& header, const std::string& path,
                   PointCloud* cloud) {
  const char* p = bytes.data() + header.data_offset;
  const char* end = bytes.data() + bytes.size();
  size_t line = 1;  // data line, counted from the first line after end_header
  auto skip_space = [&]() {
    while (p < end && (*p == ' ' || *p == '\t' || *p == '\r' || *p == '\n')) {
      if (*p == '\n') ++line;
      ++p;
    }
  };
  auto next_number = [&](const std::string& what) {
    skip_space();
    if (p >= end) {
      throw Error("cannot read PLY '" + path + "': the file ends early (expected " + what +
                  " on data line " + std::to_string(line) + ")");
    }
    const char* start = p;
    while (p < end && !(*p == ' ' || *p == '\t' || *p == '\r' || *p == '\n')) ++p;
    const std::string token(start, p);
    double v;
    if (!text::ParseDouble(token, &v)) {
      throw Error("cannot read PLY '" + path + "': malformed " + what + " '" + token +
                  "' on data line " + std::to_string(line));
    }
    return v;
  };
  for (const PlyElement& element : header.elements) {
    const bool is_vertex = element.name == "vertex";
    VertexSlots slots;
    if (is_vertex) slots = FindSlots(element, path);
    if (element.properties.empty()) continue;  // nothing to read (see ReadBinaryBody)
    std::vector<double> values(element.properties.size());
    for (uint64_t i = 0; i < element.count; ++i) {
      for (size_t k = 0; k < element.properties.size(); ++k) {
        const PlyProperty& prop = element.properties[k];
        if (prop.is_list) {
          const double count = next_number(element.name + " list count");
          if (count < 0 || count != std::floor(count) || count > 1e9) {
            throw Error("cannot read PLY '" + path + "': bad list length on data line " +
                        std::to_string(line));
          }
          for (int64_t j = 0; j < static_cast<int64_t>(count); ++j) next_number(element.name + " list item");
          values[k] = 0;
        } else {
          values[k] = next_number(element.name + " " + prop.name);
        }
      }
      if (is_vertex) StoreVertex(values, slots, cloud);
    }
  }
}

}  // namespace

void WritePly(const std::string& path, const PointCloud& cloud) {
  CheckCloud(path, cloud);
  WriteBytes(path, EncodePly(cloud));
}

void WritePlyVisibility(const std::string& path, const PointCloud& cloud) {
  CheckCloud(path, cloud);
  // .vis first: a run killed between the two renames leaves a new .vis next to an old (or no)
  // cloud, which a resume recognises by the point counts, never a new cloud with a stale .vis.
  if (!cloud.visibility.empty()) WriteBytes(path + ".vis", EncodeVisibility(cloud));
  WriteBytes(path, EncodePly(cloud));
}

PointCloud ReadPly(const std::string& path) {
  std::string bytes;
  try {
    bytes = binary::ReadWholeFile(path);
  } catch (const Error& e) {
    throw Error("cannot read PLY: " + std::string(e.what()));
  }
  return ReadPlyFromBytes(bytes, path);
}

uint64_t ReadPlyVertexCount(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error("cannot read PLY: cannot open '" + path + "'");
  // The header's lines up to end_header, as ParseHeader reads them (it stops there).
  std::string header;
  for (std::string line; header.size() < (1u << 20) && std::getline(in, line);) {
    header += line + "\n";
    if (text::Trim(line) == "end_header") break;
  }
  for (const PlyElement& element : ParseHeader(header, path).elements) {
    if (element.name == "vertex") return element.count;
  }
  return 0;
}

PointCloud ReadPlyFromBytes(const std::string& bytes, const std::string& name) {
  const PlyHeader header = ParseHeader(bytes, name);
  PointCloud cloud;
  if (header.format == PlyFormat::kAscii) {
    ReadAsciiBody(bytes, header, name, &cloud);
  } else {
    ReadBinaryBody(bytes, header, name, &cloud);
  }
  return cloud;
}

std::vector<std::vector<uint32_t>> ReadPlyVisibility(const std::string& vis_path) {
  const std::string bytes = binary::ReadWholeFile(vis_path);
  binary::Reader r(bytes, vis_path);
  const uint64_t count = r.Read<uint64_t>("the point count");
  r.NeedItems(count, 4, "visibility lists");
  std::vector<std::vector<uint32_t>> visibility(count);
  for (auto& views : visibility) {
    const uint32_t n = r.Read<uint32_t>("a visibility list length");
    r.NeedItems(n, 4, "view indices");
    views.resize(n);
    for (uint32_t& v : views) v = r.Read<uint32_t>("a view index");
  }
  if (!r.AtEnd()) r.Fail(std::to_string(r.Remaining()) + " unexpected bytes after the last list");
  return visibility;
}

void KeepPoints(PointCloud* cloud, const std::vector<uint8_t>& keep) {
  Require(keep.size() == cloud->points.size(), "KeepPoints: " + std::to_string(keep.size()) +
                                                   " flags for " + std::to_string(cloud->points.size()) +
                                                   " points");
  size_t kept = 0;
  for (size_t i = 0; i < keep.size(); ++i) {
    if (!keep[i]) continue;
    // A point before the first dropped one stays where it is: moving a vector onto itself
    // would empty it (libstdc++), losing that point's views.
    if (kept != i) {
      cloud->points[kept] = cloud->points[i];
      if (!cloud->normals.empty()) cloud->normals[kept] = cloud->normals[i];
      if (!cloud->colors.empty()) cloud->colors[kept] = cloud->colors[i];
      if (!cloud->visibility.empty()) cloud->visibility[kept] = std::move(cloud->visibility[i]);
    }
    ++kept;
  }
  cloud->points.resize(kept);
  if (!cloud->normals.empty()) cloud->normals.resize(kept);
  if (!cloud->colors.empty()) cloud->colors.resize(kept);
  if (!cloud->visibility.empty()) cloud->visibility.resize(kept);
}

}  // namespace sdmvs
