#include "sdmvs/io/colmap_model.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <unordered_map>

#include "sdmvs/core/error.h"
#include "sdmvs/util/atomic_file.h"
#include "util/binary_io.h"
#include "util/text_parse.h"

namespace fs = std::filesystem;

namespace sdmvs {
namespace {

// --- camera models -----------------------------------------------------------------------

struct CameraModelInfo {
  int id;
  const char* name;
  int num_params;
};

// COLMAP's model ids, names and parameter counts.
constexpr CameraModelInfo kCameraModels[] = {
    {0, "SIMPLE_PINHOLE", 3},        {1, "PINHOLE", 4},
    {2, "SIMPLE_RADIAL", 4},         {3, "RADIAL", 5},
    {4, "OPENCV", 8},                {5, "OPENCV_FISHEYE", 8},
    {6, "FULL_OPENCV", 12},          {7, "FOV", 5},
    {8, "SIMPLE_RADIAL_FISHEYE", 4}, {9, "RADIAL_FISHEYE", 5},
    {10, "THIN_PRISM_FISHEYE", 12},  {11, "RAD_TAN_THIN_PRISM_FISHEYE", 16},
};

const CameraModelInfo* FindModelById(int id) {
  for (const auto& m : kCameraModels) {
    if (m.id == id) return &m;
  }
  return nullptr;
}
const CameraModelInfo* FindModelByName(const std::string& name) {
  for (const auto& m : kCameraModels) {
    if (name == m.name) return &m;
  }
  return nullptr;
}

std::string UndistortHint(const std::string& model_name) {
  return "camera model " + model_name +
         " has lens distortion, which sdmvs does not model; run `colmap image_undistorter` "
         "and use its output workspace (PINHOLE / SIMPLE_PINHOLE cameras only)";
}

// --- raw records, as read from either encoding ------------------------------------------

struct RawCamera {
  int width = 0, height = 0;
  double fx = 0, fy = 0, cx = 0, cy = 0;
  std::string where;
};

struct RawImage {
  uint32_t id = 0;
  double q[4] = {1, 0, 0, 0};  // w, x, y, z
  Eigen::Vector3d t = Eigen::Vector3d::Zero();
  uint32_t camera_id = 0;
  std::string name;
  std::string where;
  int file_order = 0;  // position in the images file
};

struct RawPoint {
  uint64_t id = 0;
  Eigen::Vector3d xyz = Eigen::Vector3d::Zero();
  std::vector<uint32_t> image_ids;
  std::string where;
};

struct RawModel {
  std::string cameras_file, images_file, points_file;
  std::map<uint32_t, RawCamera> cameras;
  std::vector<RawImage> images;
  std::vector<RawPoint> points;
};

Camera MakeCamera(const RawCamera& c) {
  Camera camera;
  camera.width = c.width;
  camera.height = c.height;
  camera.K << c.fx, 0, c.cx, 0, c.fy, c.cy, 0, 0, 1;
  return camera;
}

// Validates and stores a camera whose model and parameters were read.
void AddCamera(RawModel* raw, uint32_t id, const CameraModelInfo& model, uint64_t width,
               uint64_t height, const std::vector<double>& params, const std::string& where) {
  if (model.id != 0 && model.id != 1) throw Error(where + ": " + UndistortHint(model.name));
  if (raw->cameras.count(id)) {
    throw Error(where + ": camera id " + std::to_string(id) + " is listed twice");
  }
  if (width == 0 || height == 0 || width > (1u << 30) || height > (1u << 30)) {
    throw Error(where + ": camera " + std::to_string(id) + " has an invalid size " +
                std::to_string(width) + "x" + std::to_string(height));
  }
  RawCamera c;
  c.width = static_cast<int>(width);
  c.height = static_cast<int>(height);
  if (model.id == 0) {  // SIMPLE_PINHOLE: f, cx, cy
    c.fx = c.fy = params[0];
    c.cx = params[1];
    c.cy = params[2];
  } else {  // PINHOLE: fx, fy, cx, cy
    c.fx = params[0];
    c.fy = params[1];
    c.cx = params[2];
    c.cy = params[3];
  }
  c.where = where;
  MakeCamera(c).Check(where + " (camera " + std::to_string(id) + ")");
  raw->cameras.emplace(id, c);
}

// Conversions between quaternion and rotation run in long double, so that a quaternion read
// from a file and written back drifts as little as possible (see StableQuaternion).
using LongDouble = long double;

Eigen::Matrix3d QuaternionToRotation(const double q[4], const std::string& where) {
  const Eigen::Matrix<LongDouble, 4, 1> v(q[0], q[1], q[2], q[3]);
  const LongDouble norm = v.norm();
  if (!std::isfinite(static_cast<double>(norm)) || norm < 1e-12L) {
    throw Error(where + ": the pose quaternion is zero or not finite");
  }
  const Eigen::Quaternion<LongDouble> quat(v[0] / norm, v[1] / norm, v[2] / norm, v[3] / norm);
  return quat.toRotationMatrix().cast<double>();
}

Model Assemble(RawModel raw, const std::string& image_dir) {
  for (size_t i = 0; i < raw.images.size(); ++i) raw.images[i].file_order = static_cast<int>(i);
  std::sort(raw.images.begin(), raw.images.end(),
            [](const RawImage& a, const RawImage& b) { return a.id < b.id; });
  Model model;
  std::unordered_map<uint32_t, int> view_of_image;
  std::unordered_map<std::string, const RawImage*> image_of_name;
  for (const RawImage& image : raw.images) {
    if (view_of_image.count(image.id)) {
      throw Error(image.where + ": image id " + std::to_string(image.id) + " is listed twice");
    }
    const auto named = image_of_name.find(image.name);
    if (named != image_of_name.end()) {
      throw Error(image.where + ": image name '" + image.name + "' is used by images " +
                  std::to_string(named->second->id) + " and " + std::to_string(image.id));
    }
    const auto cam = raw.cameras.find(image.camera_id);
    if (cam == raw.cameras.end()) {
      throw Error(image.where + ": image " + std::to_string(image.id) + " refers to camera " +
                  std::to_string(image.camera_id) + ", which " + raw.cameras_file +
                  " does not list");
    }
    if (!image.t.allFinite()) throw Error(image.where + ": the translation is not finite");
    View view;
    view.name = image.name;
    view.path = image_dir.empty() ? image.name : image_dir + "/" + image.name;
    view.camera = MakeCamera(cam->second);
    view.camera.R = QuaternionToRotation(image.q, image.where);
    view.camera.t = image.t;
    view.file_order = image.file_order;
    view_of_image.emplace(image.id, static_cast<int>(model.views.size()));
    image_of_name.emplace(image.name, &image);
    model.views.push_back(std::move(view));
  }

  std::sort(raw.points.begin(), raw.points.end(),
            [](const RawPoint& a, const RawPoint& b) { return a.id < b.id; });
  model.points.reserve(raw.points.size());
  for (size_t i = 0; i < raw.points.size(); ++i) {
    const RawPoint& p = raw.points[i];
    if (i > 0 && raw.points[i - 1].id == p.id) {
      throw Error(p.where + ": point id " + std::to_string(p.id) + " is listed twice");
    }
    if (!p.xyz.allFinite()) {
      throw Error(p.where + ": point " + std::to_string(p.id) + " has a non-finite position");
    }
    SparsePoint point;
    point.xyz = p.xyz;
    point.views.reserve(p.image_ids.size());
    for (uint32_t image_id : p.image_ids) {
      const auto v = view_of_image.find(image_id);
      if (v == view_of_image.end()) {
        throw Error(p.where + ": point " + std::to_string(p.id) + " refers to image " +
                    std::to_string(image_id) + ", which " + raw.images_file + " does not list");
      }
      point.views.push_back(v->second);
    }
    std::sort(point.views.begin(), point.views.end());
    point.views.erase(std::unique(point.views.begin(), point.views.end()), point.views.end());
    model.points.push_back(std::move(point));
  }
  return model;
}

// --- text reader -------------------------------------------------------------------------

std::vector<std::string> SplitLines(const std::string& bytes) {
  std::istringstream in(bytes);
  std::vector<std::string> lines;
  std::string line;
  while (std::getline(in, line)) lines.push_back(line);
  return lines;
}

bool IsDataLine(const std::string& line) {
  const std::string t = text::Trim(line);
  return !t.empty() && t[0] != '#';
}

std::string LineRef(const std::string& file, size_t index) {
  return file + " line " + std::to_string(index + 1);
}

double NeedDouble(const std::string& token, const std::string& where, const char* field) {
  double v;
  if (!text::ParseDouble(token, &v)) {
    throw Error(where + ": malformed " + std::string(field) + " '" + token + "'");
  }
  return v;
}

int64_t NeedInt(const std::string& token, const std::string& where, const char* field,
                int64_t lo, int64_t hi) {
  int64_t v;
  if (!text::ParseInt64(token, &v) || v < lo || v > hi) {
    throw Error(where + ": malformed " + std::string(field) + " '" + token + "'");
  }
  return v;
}

constexpr int64_t kMaxUint32 = 0xFFFFFFFFll;

void ReadCamerasText(const ColmapFileBytes& file, RawModel* raw) {
  const std::string& path = file.name;
  raw->cameras_file = path;
  const std::vector<std::string> lines = SplitLines(file.bytes);
  for (size_t i = 0; i < lines.size(); ++i) {
    if (!IsDataLine(lines[i])) continue;
    const std::string where = LineRef(path, i);
    const std::vector<std::string> tok = text::Tokenize(lines[i]);
    if (tok.size() < 4) {
      throw Error(where + ": expected 'CAMERA_ID MODEL WIDTH HEIGHT PARAMS...', got " +
                  std::to_string(tok.size()) + " fields");
    }
    const uint32_t id = static_cast<uint32_t>(NeedInt(tok[0], where, "camera id", 0, kMaxUint32));
    const CameraModelInfo* model = FindModelByName(tok[1]);
    if (!model) throw Error(where + ": unknown camera model '" + tok[1] + "'");
    if (model->id != 0 && model->id != 1) throw Error(where + ": " + UndistortHint(model->name));
    const int64_t width = NeedInt(tok[2], where, "width", 1, 1 << 30);
    const int64_t height = NeedInt(tok[3], where, "height", 1, 1 << 30);
    if (tok.size() != static_cast<size_t>(4 + model->num_params)) {
      throw Error(where + ": camera model " + model->name + " needs " +
                  std::to_string(model->num_params) + " parameters, got " +
                  std::to_string(tok.size() - 4));
    }
    std::vector<double> params;
    for (size_t k = 4; k < tok.size(); ++k) params.push_back(NeedDouble(tok[k], where, "camera parameter"));
    AddCamera(raw, id, *model, static_cast<uint64_t>(width), static_cast<uint64_t>(height),
              params, where);
  }
}

void ReadImagesText(const ColmapFileBytes& file, RawModel* raw) {
  const std::string& path = file.name;
  raw->images_file = path;
  const std::vector<std::string> lines = SplitLines(file.bytes);
  for (size_t i = 0; i < lines.size(); ++i) {
    if (!IsDataLine(lines[i])) continue;
    const std::string where = LineRef(path, i);
    // The image line: nine fields, then the name, which is the rest of the line (so names with
    // spaces survive).
    const std::string line = text::Trim(lines[i]);
    std::vector<std::string> tok;
    size_t pos = 0;
    for (int f = 0; f < 9; ++f) {
      while (pos < line.size() && std::isspace(static_cast<unsigned char>(line[pos]))) ++pos;
      const size_t start = pos;
      while (pos < line.size() && !std::isspace(static_cast<unsigned char>(line[pos]))) ++pos;
      if (pos == start) break;
      tok.push_back(line.substr(start, pos - start));
    }
    const std::string name = text::Trim(line.substr(std::min(pos, line.size())));
    if (tok.size() < 9 || name.empty()) {
      throw Error(where + ": expected 'IMAGE_ID QW QX QY QZ TX TY TZ CAMERA_ID NAME'");
    }
    RawImage image;
    image.where = where;
    image.id = static_cast<uint32_t>(NeedInt(tok[0], where, "image id", 0, kMaxUint32));
    for (int k = 0; k < 4; ++k) image.q[k] = NeedDouble(tok[1 + k], where, "quaternion");
    for (int k = 0; k < 3; ++k) image.t[k] = NeedDouble(tok[5 + k], where, "translation");
    image.camera_id = static_cast<uint32_t>(NeedInt(tok[8], where, "camera id", 0, kMaxUint32));
    image.name = name;
    // The second line lists the 2-D points; it may be empty or missing at the end of the file.
    if (i + 1 < lines.size()) {
      ++i;
      const std::string pwhere = LineRef(path, i);
      const std::vector<std::string> pts = text::Tokenize(lines[i]);
      if (pts.size() % 3 != 0) {
        throw Error(pwhere + ": the POINTS2D line of image " + std::to_string(image.id) +
                    " must hold (X Y POINT3D_ID) triples, got " + std::to_string(pts.size()) +
                    " fields");
      }
      for (size_t k = 0; k < pts.size(); k += 3) {
        NeedDouble(pts[k], pwhere, "2-D point x");
        NeedDouble(pts[k + 1], pwhere, "2-D point y");
        NeedInt(pts[k + 2], pwhere, "POINT3D_ID", -1, INT64_MAX);
      }
    }
    raw->images.push_back(std::move(image));
  }
}

void ReadPointsText(const ColmapFileBytes& file, RawModel* raw) {
  const std::string& path = file.name;
  raw->points_file = path;
  const std::vector<std::string> lines = SplitLines(file.bytes);
  for (size_t i = 0; i < lines.size(); ++i) {
    if (!IsDataLine(lines[i])) continue;
    const std::string where = LineRef(path, i);
    const std::vector<std::string> tok = text::Tokenize(lines[i]);
    if (tok.size() < 8 || (tok.size() - 8) % 2 != 0) {
      throw Error(where + ": expected 'POINT3D_ID X Y Z R G B ERROR (IMAGE_ID POINT2D_IDX)...'");
    }
    RawPoint p;
    p.where = where;
    p.id = static_cast<uint64_t>(NeedInt(tok[0], where, "point id", 0, INT64_MAX));
    for (int k = 0; k < 3; ++k) p.xyz[k] = NeedDouble(tok[1 + k], where, "coordinate");
    for (int k = 0; k < 3; ++k) NeedInt(tok[4 + k], where, "colour", 0, 255);
    NeedDouble(tok[7], where, "error");
    for (size_t k = 8; k < tok.size(); k += 2) {
      p.image_ids.push_back(static_cast<uint32_t>(NeedInt(tok[k], where, "image id", 0, kMaxUint32)));
      NeedInt(tok[k + 1], where, "POINT2D_IDX", 0, kMaxUint32);
    }
    raw->points.push_back(std::move(p));
  }
}

// --- binary reader -----------------------------------------------------------------------

std::string ByteRef(const binary::Reader& r, size_t offset) {
  return r.File() + " byte " + std::to_string(offset);
}

void CheckFullyRead(const binary::Reader& r) {
  if (!r.AtEnd()) {
    r.Fail(std::to_string(r.Remaining()) + " unexpected bytes after the last record");
  }
}

void ReadCamerasBinary(const ColmapFileBytes& file, RawModel* raw) {
  const std::string& path = file.name;
  raw->cameras_file = path;
  binary::Reader r(file.bytes, path);
  const uint64_t num = r.Read<uint64_t>("the camera count");
  r.NeedItems(num, 24, "cameras");
  for (uint64_t i = 0; i < num; ++i) {
    const size_t start = r.Offset();
    const uint32_t id = r.Read<uint32_t>("camera_id");
    const int32_t model_id = r.Read<int32_t>("model_id");
    const uint64_t width = r.Read<uint64_t>("width");
    const uint64_t height = r.Read<uint64_t>("height");
    const CameraModelInfo* model = FindModelById(model_id);
    const std::string where = ByteRef(r, start);
    if (!model) {
      throw Error(where + ": camera " + std::to_string(id) + " has unknown camera model id " +
                  std::to_string(model_id));
    }
    if (model->id != 0 && model->id != 1) throw Error(where + ": " + UndistortHint(model->name));
    std::vector<double> params(model->num_params);
    for (double& p : params) p = r.Read<double>("camera parameters");
    AddCamera(raw, id, *model, width, height, params, where);
  }
  CheckFullyRead(r);
}

void ReadImagesBinary(const ColmapFileBytes& file, RawModel* raw) {
  const std::string& path = file.name;
  raw->images_file = path;
  binary::Reader r(file.bytes, path);
  const uint64_t num = r.Read<uint64_t>("the image count");
  r.NeedItems(num, 4 + 7 * 8 + 4 + 1 + 8, "images");
  for (uint64_t i = 0; i < num; ++i) {
    RawImage image;
    image.where = ByteRef(r, r.Offset());
    image.id = r.Read<uint32_t>("image_id");
    for (double& q : image.q) q = r.Read<double>("quaternion");
    for (int k = 0; k < 3; ++k) image.t[k] = r.Read<double>("translation");
    image.camera_id = r.Read<uint32_t>("camera_id");
    image.name = r.ReadCString("image name");
    if (image.name.empty()) throw Error(image.where + ": image " + std::to_string(image.id) + " has an empty name");
    const uint64_t num_points2d = r.Read<uint64_t>("num_points2D");
    r.NeedItems(num_points2d, 24, "2-D points");
    for (uint64_t k = 0; k < num_points2d; ++k) {
      r.Read<double>("2-D point x");
      r.Read<double>("2-D point y");
      const size_t at = r.Offset();
      const int64_t point_id = r.Read<int64_t>("point3D_id");
      if (point_id < -1) r.FailAt(at, "invalid point3D_id " + std::to_string(point_id));
    }
    raw->images.push_back(std::move(image));
  }
  CheckFullyRead(r);
}

void ReadPointsBinary(const ColmapFileBytes& file, RawModel* raw) {
  const std::string& path = file.name;
  raw->points_file = path;
  binary::Reader r(file.bytes, path);
  const uint64_t num = r.Read<uint64_t>("the point count");
  r.NeedItems(num, 8 + 24 + 3 + 8 + 8, "points");
  raw->points.reserve(num);
  for (uint64_t i = 0; i < num; ++i) {
    RawPoint p;
    p.where = ByteRef(r, r.Offset());
    p.id = r.Read<uint64_t>("point3D_id");
    for (int k = 0; k < 3; ++k) p.xyz[k] = r.Read<double>("coordinates");
    for (int k = 0; k < 3; ++k) r.Read<uint8_t>("colour");
    r.Read<double>("error");
    const uint64_t track_length = r.Read<uint64_t>("track_length");
    r.NeedItems(track_length, 8, "track elements");
    p.image_ids.reserve(track_length);
    for (uint64_t k = 0; k < track_length; ++k) {
      p.image_ids.push_back(r.Read<uint32_t>("track image_id"));
      r.Read<uint32_t>("track point2D_idx");
    }
    raw->points.push_back(std::move(p));
  }
  CheckFullyRead(r);
}

// --- writers -----------------------------------------------------------------------------

Eigen::Vector4d RotationToQuaternion(const Eigen::Matrix3d& R) {
  const Eigen::Matrix<LongDouble, 3, 3> Rl = R.cast<LongDouble>();
  Eigen::Quaternion<LongDouble> q(Rl);
  q.normalize();
  Eigen::Matrix<LongDouble, 4, 1> v(q.w(), q.x(), q.y(), q.z());
  if (v[0] < 0) v = -v;
  return v.cast<double>();
}

// The quaternion to write for R. Writing q and reading it back gives R' = R(q), whose
// quaternion may differ from q in the last bit; iterating q -> quat(R(q)) until it repeats and
// taking the smallest element of the cycle makes write(read(write(model))) byte-identical to
// write(model).
Eigen::Vector4d StableQuaternion(const Eigen::Matrix3d& R) {
  auto less = [](const Eigen::Vector4d& a, const Eigen::Vector4d& b) {
    return std::lexicographical_compare(a.data(), a.data() + 4, b.data(), b.data() + 4);
  };
  std::vector<Eigen::Vector4d> seen{RotationToQuaternion(R)};
  for (int iteration = 0; iteration < 1000; ++iteration) {
    const double* q = seen.back().data();
    const Eigen::Vector4d next = RotationToQuaternion(QuaternionToRotation(q, "quaternion"));
    const auto it = std::find(seen.begin(), seen.end(), next);
    if (it != seen.end()) return *std::min_element(it, seen.end(), less);
    seen.push_back(next);
  }
  return seen.back();
}

// Per view, the 2-D observations (projection and point index) in the order they are listed;
// per point, the position of each observation in its view's list.
struct Observations {
  struct Obs {
    Eigen::Vector2d xy;
    size_t point;
  };
  std::vector<std::vector<Obs>> per_view;
  std::vector<std::vector<uint32_t>> index_in_view;  // per point, parallel to point.views
};

// The quaternion written for each view, and the camera a reader of the file will get (R from
// that quaternion), which the 2-D observations are projected with so that they match it.
struct WrittenPoses {
  std::vector<Eigen::Vector4d> quaternions;
  std::vector<Camera> cameras;
};

WrittenPoses ComputeWrittenPoses(const Model& model) {
  WrittenPoses poses;
  for (const View& view : model.views) {
    poses.quaternions.push_back(StableQuaternion(view.camera.R));
    Camera camera = view.camera;
    camera.R = QuaternionToRotation(poses.quaternions.back().data(), "quaternion");
    poses.cameras.push_back(camera);
  }
  return poses;
}

Observations CollectObservations(const Model& model, const WrittenPoses& poses,
                                 const std::string& dir) {
  Observations obs;
  obs.per_view.resize(model.views.size());
  obs.index_in_view.resize(model.points.size());
  for (size_t j = 0; j < model.points.size(); ++j) {
    for (int v : model.points[j].views) {
      if (v < 0 || static_cast<size_t>(v) >= model.views.size()) {
        throw Error("cannot write the COLMAP model in '" + dir + "': point " + std::to_string(j) +
                    " refers to view " + std::to_string(v) + " of " +
                    std::to_string(model.views.size()));
      }
      const Eigen::Vector2d xy = poses.cameras[v].Project(model.points[j].xyz);
      obs.index_in_view[j].push_back(static_cast<uint32_t>(obs.per_view[v].size()));
      obs.per_view[v].push_back({xy, j});
    }
  }
  return obs;
}

void CheckWritable(const Model& model, const std::string& dir) {
  for (size_t i = 0; i < model.views.size(); ++i) {
    const std::string& name = model.views[i].name;
    if (name.empty() || name != text::Trim(name) || name.find_first_of("\n\r") != std::string::npos ||
        name.find('\0') != std::string::npos) {
      throw Error("cannot write the COLMAP model in '" + dir + "': view " + std::to_string(i) +
                  " has a name that COLMAP cannot store ('" + name + "')");
    }
  }
}

std::string Num(double v) {
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%.17g", v);
  return buf;
}

}  // namespace

Model ReadColmapModel(const std::string& sparse_dir, const std::string& image_dir) {
  std::error_code ec;
  if (!fs::is_directory(sparse_dir, ec)) {
    throw Error("cannot read the COLMAP model: '" + sparse_dir + "' is not a folder");
  }
  auto pick = [&](const std::string& stem) {
    const std::string bin = sparse_dir + "/" + stem + ".bin";
    const std::string txt = sparse_dir + "/" + stem + ".txt";
    std::string path;
    if (fs::exists(bin, ec)) {
      path = bin;
    } else if (fs::exists(txt, ec)) {
      path = txt;
    } else {
      throw Error("cannot read the COLMAP model: neither '" + bin + "' nor '" + txt + "' exists");
    }
    return ColmapFileBytes{path, binary::ReadWholeFile(path)};
  };
  ColmapModelBytes files;
  files.cameras = pick("cameras");
  files.images = pick("images");
  files.points3D = pick("points3D");
  return ReadColmapModel(files, image_dir);
}

Model ReadColmapModel(const ColmapModelBytes& files, const std::string& image_dir) {
  auto is_binary = [](const ColmapFileBytes& file) {
    const std::string& n = file.name;
    return n.size() >= 4 && n.compare(n.size() - 4, 4, ".bin") == 0;
  };
  RawModel raw;
  auto read = [&](const ColmapFileBytes& file, void (*read_bin)(const ColmapFileBytes&, RawModel*),
                  void (*read_txt)(const ColmapFileBytes&, RawModel*)) {
    (is_binary(file) ? read_bin : read_txt)(file, &raw);
  };
  read(files.cameras, ReadCamerasBinary, ReadCamerasText);
  read(files.images, ReadImagesBinary, ReadImagesText);
  read(files.points3D, ReadPointsBinary, ReadPointsText);
  return Assemble(std::move(raw), image_dir);
}

void WriteColmapModelText(const Model& model, const std::string& sparse_dir) {
  CheckWritable(model, sparse_dir);
  const WrittenPoses poses = ComputeWrittenPoses(model);
  const Observations obs = CollectObservations(model, poses, sparse_dir);
  const size_t n = model.views.size();

  WriteFileAtomically(sparse_dir + "/cameras.txt", [&](std::ostream& out) {
    out << "# Camera list with one line of data per camera:\n"
        << "#   CAMERA_ID, MODEL, WIDTH, HEIGHT, PARAMS[]\n"
        << "# Number of cameras: " << n << "\n";
    for (size_t i = 0; i < n; ++i) {
      const Camera& c = model.views[i].camera;
      out << i + 1 << " PINHOLE " << c.width << " " << c.height << " " << Num(c.fx()) << " "
          << Num(c.fy()) << " " << Num(c.cx()) << " " << Num(c.cy()) << "\n";
    }
  });

  WriteFileAtomically(sparse_dir + "/images.txt", [&](std::ostream& out) {
    size_t total = 0;
    for (const auto& v : obs.per_view) total += v.size();
    out << "# Image list with two lines of data per image:\n"
        << "#   IMAGE_ID, QW, QX, QY, QZ, TX, TY, TZ, CAMERA_ID, NAME\n"
        << "#   POINTS2D[] as (X, Y, POINT3D_ID)\n"
        << "# Number of images: " << n << ", mean observations per image: "
        << (n ? static_cast<double>(total) / n : 0.0) << "\n";
    for (size_t i = 0; i < n; ++i) {
      const Camera& c = model.views[i].camera;
      const Eigen::Vector4d& q = poses.quaternions[i];
      out << i + 1 << " " << Num(q[0]) << " " << Num(q[1]) << " " << Num(q[2]) << " "
          << Num(q[3]) << " " << Num(c.t.x()) << " " << Num(c.t.y()) << " " << Num(c.t.z())
          << " " << i + 1 << " " << model.views[i].name << "\n";
      std::string line;
      for (const auto& o : obs.per_view[i]) {
        if (!line.empty()) line += ' ';
        line += Num(o.xy.x()) + " " + Num(o.xy.y()) + " " + std::to_string(o.point + 1);
      }
      out << line << "\n";
    }
  });

  WriteFileAtomically(sparse_dir + "/points3D.txt", [&](std::ostream& out) {
    out << "# 3D point list with one line of data per point:\n"
        << "#   POINT3D_ID, X, Y, Z, R, G, B, ERROR, TRACK[] as (IMAGE_ID, POINT2D_IDX)\n"
        << "# Number of points: " << model.points.size() << "\n";
    for (size_t j = 0; j < model.points.size(); ++j) {
      const SparsePoint& p = model.points[j];
      out << j + 1 << " " << Num(p.xyz.x()) << " " << Num(p.xyz.y()) << " " << Num(p.xyz.z())
          << " 128 128 128 0";
      for (size_t k = 0; k < p.views.size(); ++k) {
        out << " " << p.views[k] + 1 << " " << obs.index_in_view[j][k];
      }
      out << "\n";
    }
  });
}

void WriteColmapModelBinary(const Model& model, const std::string& sparse_dir) {
  CheckWritable(model, sparse_dir);
  const WrittenPoses poses = ComputeWrittenPoses(model);
  const Observations obs = CollectObservations(model, poses, sparse_dir);
  const size_t n = model.views.size();
  auto write_bytes = [](const std::string& bytes) {
    return [&bytes](std::ostream& out) {
      out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
    };
  };

  std::string cameras;
  binary::Append<uint64_t>(&cameras, n);
  for (size_t i = 0; i < n; ++i) {
    const Camera& c = model.views[i].camera;
    binary::Append<uint32_t>(&cameras, static_cast<uint32_t>(i + 1));
    binary::Append<int32_t>(&cameras, 1);  // PINHOLE
    binary::Append<uint64_t>(&cameras, static_cast<uint64_t>(c.width));
    binary::Append<uint64_t>(&cameras, static_cast<uint64_t>(c.height));
    for (double p : {c.fx(), c.fy(), c.cx(), c.cy()}) binary::Append<double>(&cameras, p);
  }
  WriteFileAtomically(sparse_dir + "/cameras.bin", write_bytes(cameras));

  std::string images;
  binary::Append<uint64_t>(&images, n);
  for (size_t i = 0; i < n; ++i) {
    const Camera& c = model.views[i].camera;
    binary::Append<uint32_t>(&images, static_cast<uint32_t>(i + 1));
    const Eigen::Vector4d& q = poses.quaternions[i];
    for (int k = 0; k < 4; ++k) binary::Append<double>(&images, q[k]);
    for (int k = 0; k < 3; ++k) binary::Append<double>(&images, c.t[k]);
    binary::Append<uint32_t>(&images, static_cast<uint32_t>(i + 1));
    images += model.views[i].name;
    images += '\0';
    binary::Append<uint64_t>(&images, obs.per_view[i].size());
    for (const auto& o : obs.per_view[i]) {
      binary::Append<double>(&images, o.xy.x());
      binary::Append<double>(&images, o.xy.y());
      binary::Append<int64_t>(&images, static_cast<int64_t>(o.point + 1));
    }
  }
  WriteFileAtomically(sparse_dir + "/images.bin", write_bytes(images));

  std::string points;
  binary::Append<uint64_t>(&points, model.points.size());
  for (size_t j = 0; j < model.points.size(); ++j) {
    const SparsePoint& p = model.points[j];
    binary::Append<uint64_t>(&points, j + 1);
    for (int k = 0; k < 3; ++k) binary::Append<double>(&points, p.xyz[k]);
    for (int k = 0; k < 3; ++k) binary::Append<uint8_t>(&points, 128);
    binary::Append<double>(&points, 0.0);
    binary::Append<uint64_t>(&points, p.views.size());
    for (size_t k = 0; k < p.views.size(); ++k) {
      binary::Append<uint32_t>(&points, static_cast<uint32_t>(p.views[k] + 1));
      binary::Append<uint32_t>(&points, obs.index_in_view[j][k]);
    }
  }
  WriteFileAtomically(sparse_dir + "/points3D.bin", write_bytes(points));
}

}  // namespace sdmvs
