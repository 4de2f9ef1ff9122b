#include "sdmvs/io/mvsnet.h"

#include <Eigen/LU>
#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>

#include "sdmvs/core/error.h"
#include "sdmvs/core/image.h"
#include "util/token_stream.h"

namespace fs = std::filesystem;

namespace sdmvs {
namespace {

constexpr int kDefaultDepthPlanes = 192;  // MVSNet's default number of depth hypotheses

std::string IdName(int64_t id) {
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%08lld", static_cast<long long>(id));
  return buf;
}

// Cam files are "<digits>_cam.txt"; returns -1 for other names.
int64_t CamFileId(const std::string& name) {
  const std::string suffix = "_cam.txt";
  if (name.size() <= suffix.size() || name.compare(name.size() - suffix.size(), suffix.size(), suffix) != 0) {
    return -1;
  }
  const std::string digits = name.substr(0, name.size() - suffix.size());
  if (digits.empty() || digits.size() > 9 ||
      !std::all_of(digits.begin(), digits.end(), [](char c) { return c >= '0' && c <= '9'; })) {
    return -1;
  }
  return std::stoll(digits);
}

std::string FindImage(const std::string& image_dir, int64_t id) {
  static const char* kExtensions[] = {".jpg", ".png", ".jpeg", ".JPG", ".PNG", ".JPEG",
                                      ".tif", ".tiff", ".bmp", ".webp", ".pfm"};
  for (const char* ext : kExtensions) {
    const std::string name = IdName(id) + ext;
    std::error_code ec;
    if (fs::is_regular_file(image_dir + "/" + name, ec)) return name;
  }
  throw Error("cannot read image '" + image_dir + "/" + IdName(id) +
              ".jpg': no image file for view " + std::to_string(id) +
              " (tried .jpg, .png, .jpeg, .tif, .bmp, .webp and upper-case forms)");
}

// Opens a text input, with the same errors as the other readers.
std::ifstream OpenText(const std::string& path) {
  std::error_code ec;
  if (!fs::is_regular_file(path, ec)) throw Error("cannot open '" + path + "': no such file");
  std::ifstream in(path);
  if (!in) throw Error("cannot open '" + path + "'");
  return in;
}

}  // namespace

MvsnetCam ReadMvsnetCam(std::istream& stream, const std::string& name) {
  text::TokenStream in(stream, name);
  MvsnetCam cam;
  auto expect_word = [&](const char* word) {
    const int line = in.Line();
    const std::string t = in.Next(std::string("'") + word + "'");
    if (t != word) in.FailAt(line, std::string("expected '") + word + "', got '" + t + "'");
  };
  expect_word("extrinsic");
  Eigen::Matrix4d E;
  for (int r = 0; r < 4; ++r) {
    for (int c = 0; c < 4; ++c) E(r, c) = in.NextDouble("extrinsic value");
  }
  if (E(3, 0) != 0 || E(3, 1) != 0 || E(3, 2) != 0 || E(3, 3) != 1) {
    throw Error(name + ": the extrinsic's last row must be 0 0 0 1");
  }
  expect_word("intrinsic");
  Eigen::Matrix3d K;
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) K(r, c) = in.NextDouble("intrinsic value");
  }
  // Cam files are often printed with 6 significant digits (DTU), which leaves R about 1e-6
  // away from a rotation; snap nearly-orthonormal matrices to the nearest rotation so that
  // Camera::Check's 1e-6 tolerance does not reject them. Anything further off is left for
  // Check to report.
  Eigen::Matrix3d R = E.topLeftCorner<3, 3>();
  const double deviation = R.allFinite()
      ? (R.transpose() * R - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff() : 1.0;
  if (deviation > 1e-12 && deviation < 1e-3 && R.determinant() > 0) {
    const Eigen::JacobiSVD<Eigen::Matrix3d> svd(R, Eigen::ComputeFullU | Eigen::ComputeFullV);
    R = svd.matrixU() * svd.matrixV().transpose();
  }
  cam.camera.R = R;
  cam.camera.t = E.topRightCorner<3, 1>();
  cam.camera.K = K;
  // Optional: depth_min interval [num [max]].
  std::vector<double> depth;
  std::vector<int> lines;
  while (!in.AtEnd()) {
    lines.push_back(in.Line());
    depth.push_back(in.NextDouble("depth range value"));
  }
  if (depth.size() == 1 || depth.size() > 4) {
    in.FailAt(lines.empty() ? in.Line() : lines[0],
              "the depth line must be 'depth_min interval [num [max]]', got " +
                  std::to_string(depth.size()) + " values");
  }
  if (depth.size() >= 2) {
    const double num = depth.size() >= 3 ? depth[2] : kDefaultDepthPlanes;
    cam.depth_min = depth[0];
    cam.depth_max = depth.size() == 4 ? depth[3] : depth[0] + depth[1] * (num - 1);
    if (!(cam.depth_min > 0) || !(cam.depth_max > cam.depth_min) || !std::isfinite(cam.depth_max)) {
      in.FailAt(lines[0], "invalid depth range [" + std::to_string(cam.depth_min) + ", " +
                              std::to_string(cam.depth_max) + "]");
    }
  }
  return cam;
}

std::vector<std::vector<int>> ReadMvsnetPairs(std::istream& stream, const std::string& name,
                                              const std::vector<int64_t>& view_ids) {
  text::TokenStream pair(stream, name);
  std::map<int64_t, int> index_of_id;
  for (size_t i = 0; i < view_ids.size(); ++i) index_of_id[view_ids[i]] = static_cast<int>(i);
  const int64_t count = pair.NextInt("the number of views", 0, 1 << 24);
  std::vector<std::vector<int>> pairs(view_ids.size());
  std::vector<bool> seen(view_ids.size(), false);
  auto lookup = [&](int64_t id, int line, const char* role) {
    const auto it = index_of_id.find(id);
    if (it == index_of_id.end()) {
      pair.FailAt(line, std::string(role) + " view id " + std::to_string(id) + " has no cams/" +
                            IdName(id) + "_cam.txt");
    }
    return it->second;
  };
  for (int64_t i = 0; i < count; ++i) {
    const int line = pair.Line();
    const int ref = lookup(pair.NextInt("reference view id", 0, INT32_MAX), line, "reference");
    if (seen[ref]) pair.FailAt(line, "reference view " + IdName(view_ids[ref]) + " is listed twice");
    seen[ref] = true;
    const int64_t m = pair.NextInt("number of source views", 0, 1 << 20);
    std::vector<std::pair<double, int>> sources;
    for (int64_t k = 0; k < m; ++k) {
      const int sline = pair.Line();
      const int src = lookup(pair.NextInt("source view id", 0, INT32_MAX), sline, "source");
      const double score = pair.NextDouble("source view score");
      if (!(score > 0) || src == ref) continue;  // MVSNet marks unusable pairs with score <= 0
      sources.emplace_back(score, src);
    }
    std::stable_sort(sources.begin(), sources.end(),
                     [](const auto& a, const auto& b) { return a.first > b.first; });
    for (const auto& s : sources) {
      if (std::find(pairs[ref].begin(), pairs[ref].end(), s.second) == pairs[ref].end()) {
        pairs[ref].push_back(s.second);
      }
    }
  }
  if (!pair.AtEnd()) pair.Fail("unexpected data after the last view ('" + pair.Peek() + "')");
  return pairs;
}

Model ReadMvsnetModel(const std::string& root) {
  const std::string cams_dir = root + "/cams";
  const std::string image_dir = root + "/images";
  const std::string pair_path = root + "/pair.txt";
  std::error_code ec;
  if (!fs::is_directory(cams_dir, ec)) throw Error("cannot read MVSNet input: '" + cams_dir + "' is not a folder");

  std::map<int64_t, std::string> cam_files;
  for (const auto& entry : fs::directory_iterator(cams_dir, ec)) {
    const int64_t id = CamFileId(entry.path().filename().string());
    if (id >= 0) cam_files[id] = entry.path().string();
  }
  if (cam_files.empty()) throw Error("cannot read MVSNet input: no <id>_cam.txt files in '" + cams_dir + "'");

  Model model;
  std::vector<int64_t> view_ids;
  for (const auto& [id, path] : cam_files) {
    std::ifstream cam_file = OpenText(path);
    MvsnetCam cam = ReadMvsnetCam(cam_file, path);
    View view;
    view.name = FindImage(image_dir, id);
    view.path = image_dir + "/" + view.name;
    ReadImageSize(view.path, &cam.camera.width, &cam.camera.height);
    view.camera = cam.camera;
    view.camera.Check(path);
    view_ids.push_back(id);
    model.views.push_back(view);
    model.depth_min.push_back(cam.depth_min);
    model.depth_max.push_back(cam.depth_max);
  }
  const bool any_depth = std::any_of(model.depth_min.begin(), model.depth_min.end(), [](double d) { return d > 0; });
  if (!any_depth) {
    model.depth_min.clear();
    model.depth_max.clear();
  }

  std::ifstream pair_file = OpenText(pair_path);
  model.pairs = ReadMvsnetPairs(pair_file, pair_path, view_ids);
  return model;
}

}  // namespace sdmvs
