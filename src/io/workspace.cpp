#include "sdmvs/io/workspace.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <filesystem>
#include <limits>
#include <iostream>
#include <sstream>

#include "sdmvs/core/error.h"
#include "sdmvs/core/image.h"
#include "sdmvs/io/colmap_model.h"
#include "sdmvs/io/middlebury.h"
#include "sdmvs/io/mvsnet.h"
#include "sdmvs/io/region_of_interest.h"
#include "sdmvs/io/view_selection.h"
#include "sdmvs/util/digest.h"

namespace fs = std::filesystem;

namespace sdmvs {
namespace {

bool IsDir(const std::string& p) {
  std::error_code ec;
  return fs::is_directory(p, ec);
}
bool IsFile(const std::string& p) {
  std::error_code ec;
  return fs::is_regular_file(p, ec);
}

bool HasColmapCameras(const std::string& dir) {
  return IsFile(dir + "/cameras.bin") || IsFile(dir + "/cameras.txt");
}

// The sparse folder of a COLMAP-style workspace, or "" when there is none: sparse/,
// sparse/0 (a mapper output copied as is), ETH3D's dslr_calibration_undistorted/.
std::string FindColmapSparse(const std::string& root) {
  for (const char* sub : {"/sparse", "/sparse/0", "/dslr_calibration_undistorted"}) {
    if (HasColmapCameras(root + sub)) return root + sub;
  }
  return "";
}

bool IsMvsnet(const std::string& root) {
  return IsDir(root + "/cams") && IsFile(root + "/pair.txt");
}

std::vector<std::string> FindParFiles(const std::string& root) {
  std::vector<std::string> found;
  std::error_code ec;
  for (const auto& entry : fs::directory_iterator(root, ec)) {
    const std::string name = entry.path().filename().string();
    if (entry.is_regular_file(ec) && name.size() > 8 &&
        name.compare(name.size() - 8, 8, "_par.txt") == 0) {
      found.push_back(entry.path().string());
    }
  }
  std::sort(found.begin(), found.end());
  return found;
}

std::string Trimmed(std::string path) {
  while (path.size() > 1 && path.back() == '/') path.pop_back();
  return path;
}

Model LoadColmap(const std::string& root, const WorkspaceOptions& options) {
  std::string sparse = options.sparse_path.empty() ? FindColmapSparse(root) : Trimmed(options.sparse_path);
  if (sparse.empty()) {
    throw Error("no COLMAP model in '" + root + "': expected sparse/cameras.{bin,txt} "
                "(or sparse/0/, dslr_calibration_undistorted/); use --sparse_path");
  }
  const std::string images = options.image_path.empty() ? root + "/images" : Trimmed(options.image_path);
  return ReadColmapModel(sparse, images);
}

Model LoadMvsnet(const std::string& root, const WorkspaceOptions& options) {
  Model model = ReadMvsnetModel(root);
  if (!options.image_path.empty()) {
    for (View& v : model.views) v.path = Trimmed(options.image_path) + "/" + v.name;
  }
  return model;
}

Model LoadMiddlebury(const std::string& root, const WorkspaceOptions& options) {
  std::string par = options.sparse_path;
  if (par.empty()) {
    const std::vector<std::string> found = FindParFiles(root);
    if (found.empty()) throw Error("no *_par.txt file in '" + root + "'; use --sparse_path");
    if (found.size() > 1) {
      throw Error("several *_par.txt files in '" + root + "' ('" + found[0] + "', '" + found[1] +
                  "', ...); choose one with --sparse_path");
    }
    par = found[0];
  }
  std::string images = Trimmed(options.image_path);
  if (images.empty()) images = IsDir(root + "/images") ? root + "/images" : root;
  return ReadMiddleburyModel(par, images);
}

bool IsImageFile(const fs::path& path) {
  std::string ext = path.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return std::tolower(c); });
  return ext == ".jpg" || ext == ".jpeg" || ext == ".png" || ext == ".tif" || ext == ".tiff" ||
         ext == ".bmp" || ext == ".pgm" || ext == ".ppm";
}

bool HoldsImages(const std::string& dir) {
  std::error_code ec;
  for (const auto& entry : fs::directory_iterator(dir, ec)) {
    if (entry.is_regular_file(ec) && IsImageFile(entry.path())) return true;
  }
  return false;
}

// The nearest folder above `dir` (at most three levels) that holds images/ and a COLMAP model,
// or "": the workspace a user most likely meant when pointing inside it.
std::string EnclosingWorkspace(const std::string& dir) {
  std::error_code ec;
  fs::path p = fs::absolute(dir, ec).lexically_normal();
  if (!p.empty() && p.filename().empty()) p = p.parent_path();  // a trailing slash
  for (int up = 0; up < 3 && p.has_parent_path() && p != p.parent_path(); ++up) {
    p = p.parent_path();
    if (IsDir((p / "images").string()) && !FindColmapSparse(p.string()).empty()) return p.string();
  }
  return "";
}

// The error for a folder that is part of a workspace rather than one: a sparse model folder
// (sparse/, sparse/0) or the images folder. "" when `root` is neither.
std::string InsideWorkspaceError(const std::string& root) {
  std::string what;
  if (HasColmapCameras(root) || HasColmapCameras(root + "/0")) {
    what = "'" + root + "' is a COLMAP sparse model folder, not a workspace";
  } else if (HoldsImages(root)) {
    what = "'" + root + "' holds images but no model (no sparse/, cams/ or *_par.txt)";
  } else {
    return "";
  }
  const std::string workspace = EnclosingWorkspace(root);
  return what + ": give the workspace folder that contains images/ and sparse/" +
         (workspace.empty() ? std::string(" (colmap image_undistorter writes one)")
                            : " ('" + workspace + "')");
}

std::string DetectFormat(const std::string& root, const WorkspaceOptions& options) {
  if (options.input_format != "auto") return options.input_format;
  if (!options.sparse_path.empty()) {
    if (HasColmapCameras(Trimmed(options.sparse_path))) return "colmap";
    if (IsFile(options.sparse_path)) return "middlebury";
  }
  if (!FindColmapSparse(root).empty()) return "colmap";
  if (IsMvsnet(root)) return "mvsnet";
  if (!FindParFiles(root).empty()) return "middlebury";
  const std::string inside = InsideWorkspaceError(root);
  if (!inside.empty()) throw Error(inside);
  throw Error("cannot tell the input format of '" + root +
              "': expected sparse/cameras.{bin,txt} (COLMAP), cams/ and pair.txt (MVSNet) or a "
              "*_par.txt file (Middlebury); set --input_format");
}

// The folder the model's image names are relative to: view.path without "/<name>".
std::string ImagesFolder(const View& view) {
  const std::string& path = view.path;
  const std::string& name = view.name;
  if (path.size() > name.size() + 1 && path.compare(path.size() - name.size(), name.size(), name) == 0 &&
      path[path.size() - name.size() - 1] == '/') {
    return path.substr(0, path.size() - name.size() - 1);
  }
  return fs::path(path).parent_path().string();
}

// One message when no image of the model is there at all (a missing or empty images folder,
// or the wrong one), instead of naming the first image that is missing.
void CheckImagesFolder(const Model& model) {
  if (model.views.empty()) return;
  for (const View& view : model.views) {
    std::error_code ec;
    if (fs::exists(view.path, ec)) return;
  }
  const std::string folder = ImagesFolder(model.views[0]);
  const std::string listed = std::to_string(model.views.size()) + " images the model lists (e.g. '" +
                             model.views[0].name + "')";
  if (!IsDir(folder)) {
    throw Error("images folder '" + folder + "' does not exist: give the workspace folder that "
                "contains images/ and sparse/, or the folder of the " + listed +
                " with --image_path");
  }
  std::error_code ec;
  if (fs::directory_iterator(folder, ec) == fs::directory_iterator()) {
    throw Error("images folder '" + folder + "' is empty: copy the " + listed +
                " there, or give their folder with --image_path");
  }
  throw Error("images folder '" + folder + "' holds none of the " + listed +
              ": give the folder they are in with --image_path");
}

std::string MapPath(const Workspace& ws, int view, const std::string& folder,
                    const std::string& kind) {
  Require(view >= 0 && view < static_cast<int>(ws.model.views.size()),
          "view index " + std::to_string(view) + " is out of range (" +
              std::to_string(ws.model.views.size()) + " views)");
  Require(!kind.empty(), "the map kind (photometric / geometric) must not be empty");
  return ws.output_root + "/stereo/" + folder + "/" + ws.model.views[view].name + "." + kind + ".bin";
}

}  // namespace

void ParseBoundingBox(const std::string& text, Eigen::Vector3d* min, Eigen::Vector3d* max) {
  std::vector<double> v;
  std::stringstream ss(text);
  std::string item;
  while (std::getline(ss, item, ',')) {
    char* end = nullptr;
    const double value = std::strtod(item.c_str(), &end);
    Require(end != item.c_str() && *end == '\0' && std::isfinite(value),
            "--bbox '" + text + "': '" + item + "' is not a number (expected xmin,ymin,zmin,xmax,ymax,zmax)");
    v.push_back(value);
  }
  Require(v.size() == 6, "--bbox '" + text + "': expected 6 numbers xmin,ymin,zmin,xmax,ymax,zmax");
  *min = Eigen::Vector3d(v[0], v[1], v[2]);
  *max = Eigen::Vector3d(v[3], v[4], v[5]);
  Require((min->array() < max->array()).all(), "--bbox '" + text + "': each min must be below its max");
}

void WorkspaceOptions::Check() const {
  Require(input_format == "auto" || input_format == "colmap" || input_format == "mvsnet" ||
              input_format == "middlebury",
          "--input_format must be one of auto, colmap, mvsnet, middlebury; got '" + input_format + "'");
  Require(max_src_images >= 1 && max_src_images <= 32,
          "--max_src_images must be in 1..32, got " + std::to_string(max_src_images));
  Require(std::isfinite(min_triangulation_angle) && min_triangulation_angle >= 0 &&
              min_triangulation_angle < 90,
          "--min_triangulation_angle must be in [0, 90) degrees, got " +
              std::to_string(min_triangulation_angle));
  Require(std::isfinite(depth_min) && depth_min >= 0,
          "--depth_min must be >= 0 (0 = from the input), got " + std::to_string(depth_min));
  Require(std::isfinite(depth_max) && depth_max >= 0,
          "--depth_max must be >= 0 (0 = from the input), got " + std::to_string(depth_max));
  if (!bbox.empty()) {
    Eigen::Vector3d lo, hi;
    ParseBoundingBox(bbox, &lo, &hi);
  }
  Require(roi == "sparse" || roi == "none",
          "--roi must be one of sparse, none; got '" + roi + "'");
  SparseRoiOptions sparse_roi;
  sparse_roi.margin = roi_margin;
  sparse_roi.Check();
  Require(support_plane == "auto" || support_plane == "remove" || support_plane == "keep",
          "--support_plane must be one of auto, remove, keep; got '" + support_plane + "'");
  Require(depth_min == 0 || depth_max == 0 || depth_min < depth_max,
          "--depth_min (" + std::to_string(depth_min) + ") must be below --depth_max (" +
              std::to_string(depth_max) + ")");
  Require(max_image_size >= 0, "--max_image_size must be >= 0 (0 = full resolution), got " +
                                   std::to_string(max_image_size));
}

void WorkspaceOptions::Print() const {
  std::cout << "[general]\n";
  VisitWorkspaceOptions(*this, [](const char* name, const auto& value, const char*) {
    std::cout << "  " << name << " = " << value << "\n";
  });
}

std::string Workspace::DepthMapPath(int view, const std::string& kind) const {
  return MapPath(*this, view, "depth_maps", kind);
}
std::string Workspace::NormalMapPath(int view, const std::string& kind) const {
  return MapPath(*this, view, "normal_maps", kind);
}
std::string Workspace::CostMapPath(int view, const std::string& kind) const {
  return MapPath(*this, view, "cost_maps", kind);
}
std::string Workspace::FusedPath() const { return output_root + "/fused.ply"; }

std::string Workspace::MapsRecordName(int view, const std::string& kind) const {
  return (fs::path(output_root) / "stereo" / "intermediate" / (model.views[view].name + "." + kind))
      .string();
}

std::string Workspace::DescribeViewForDigest(int view) const {
  const View& v = model.views[view];
  const Camera& c = v.camera;
  std::string text = v.name + " " +
                     (static_cast<size_t>(view) < image_digests.size() ? image_digests[view]
                                                                        : FileBytesDigest(v.path));
  text += " camera " + std::to_string(c.width) + "x" + std::to_string(c.height);
  for (int r = 0; r < 3; ++r) {
    for (int k = 0; k < 3; ++k) text += " " + DigestValue(c.K(r, k));
  }
  text += " pose";
  for (int r = 0; r < 3; ++r) {
    for (int k = 0; k < 3; ++k) text += " " + DigestValue(c.R(r, k));
  }
  for (int r = 0; r < 3; ++r) text += " " + DigestValue(c.t(r));
  if (static_cast<size_t>(view) < problems.size()) {
    const Problem& p = problems[view];
    text += " depth " + DigestValue(p.depth_min) + " " + DigestValue(p.depth_max) + " sources";
    for (int s : p.srcs) text += " " + model.views[s].name;
  }
  return text;
}

Workspace LoadWorkspace(const std::string& root_in, const WorkspaceOptions& options) {
  options.Check();
  const std::string root = Trimmed(root_in);
  Require(IsDir(root), "workspace '" + root + "' is not a folder");
  Workspace ws;
  ws.root = root;
  ws.output_root = options.output_path.empty() ? root : Trimmed(options.output_path);
  ws.format = DetectFormat(root, options);
  if (ws.format == "colmap") {
    ws.model = LoadColmap(root, options);
  } else if (ws.format == "mvsnet") {
    ws.model = LoadMvsnet(root, options);
  } else {
    ws.model = LoadMiddlebury(root, options);
  }
  Model& model = ws.model;
  Require(model.views.size() >= 2, "workspace '" + root + "' has " +
                                       std::to_string(model.views.size()) +
                                       (model.views.size() == 1 ? " view" : " views") +
                                       "; multi-view stereo needs at least 2");

  CheckImagesFolder(model);
  for (View& view : model.views) {
    view.camera.Check("camera of image '" + view.name + "'");
    ws.input_cameras.push_back(view.camera);
    int width = 0, height = 0;
    ReadImageSize(view.path, &width, &height);
    if (width != view.camera.width || height != view.camera.height) {
      throw Error("image '" + view.path + "' is " + std::to_string(width) + "x" +
                  std::to_string(height) + " but its camera says " +
                  std::to_string(view.camera.width) + "x" + std::to_string(view.camera.height));
    }
    if (options.max_image_size > 0 && std::max(width, height) > options.max_image_size) {
      const double scale = static_cast<double>(options.max_image_size) / std::max(width, height);
      const int w = std::max(1, static_cast<int>(std::lround(width * scale)));
      const int h = std::max(1, static_cast<int>(std::lround(height * scale)));
      view.camera = view.camera.Resized(w, h);
    }
    ws.image_digests.push_back(FileBytesDigest(view.path));
  }

  ws.support_plane = options.support_plane;
  if (options.bbox.empty() && options.roi == "sparse") {
    SparseRoiOptions sparse_roi;
    sparse_roi.margin = options.roi_margin;
    const SparseRoi roi = EstimateSparseRoi(model.points, sparse_roi);
    ws.roi_points = roi.points;
    if (roi.found) {
      ws.has_roi = true;
      ws.roi_source = "sparse";
      ws.roi_min = roi.min;
      ws.roi_max = roi.max;
    }
  }
  if (!options.bbox.empty()) {
    ws.has_roi = true;
    ws.roi_source = "bbox";
    ParseBoundingBox(options.bbox, &ws.roi_min, &ws.roi_max);
    // Depth range of each view: the box corners' camera depths, 2 % margin either side.
    model.depth_min.assign(model.views.size(), 0.0);
    model.depth_max.assign(model.views.size(), 0.0);
    for (size_t i = 0; i < model.views.size(); ++i) {
      double lo = std::numeric_limits<double>::max(), hi = 0;
      for (int c = 0; c < 8; ++c) {
        const Eigen::Vector3d X((c & 1) ? ws.roi_max.x() : ws.roi_min.x(), (c & 2) ? ws.roi_max.y() : ws.roi_min.y(),
                                (c & 4) ? ws.roi_max.z() : ws.roi_min.z());
        const double z = model.views[i].camera.ToCamera(X).z();
        lo = std::min(lo, z);
        hi = std::max(hi, z);
      }
      Require(hi > 0, "--bbox '" + options.bbox + "' lies behind view '" + model.views[i].name + "'");
      model.depth_min[i] = std::max(0.98 * lo, 1e-3 * hi);
      model.depth_max[i] = 1.02 * hi;
    }
  }

  ViewSelectionOptions selection;
  selection.max_src_images = options.max_src_images;
  selection.min_triangulation_angle = options.min_triangulation_angle;
  const bool force_both = options.depth_min > 0 && options.depth_max > 0;
  if (force_both) {
    // Both ends forced: views without sparse points need no range of their own.
    Model forced = model;
    forced.depth_min.assign(model.views.size(), options.depth_min);
    forced.depth_max.assign(model.views.size(), options.depth_max);
    ws.problems = SelectViews(forced, selection);
  } else {
    ws.problems = SelectViews(model, selection);
    for (Problem& p : ws.problems) {
      if (options.depth_min > 0) p.depth_min = options.depth_min;
      if (options.depth_max > 0) p.depth_max = options.depth_max;
      if (!(p.depth_min < p.depth_max)) {
        throw Error("view '" + model.views[p.ref].name + "': depth range [" +
                    std::to_string(p.depth_min) + ", " + std::to_string(p.depth_max) +
                    "] is empty after applying --depth_min / --depth_max");
      }
    }
  }
  return ws;
}

}  // namespace sdmvs
