#include "sdmvs/io/colmap_dense_workspace.h"

#include <unistd.h>

#include <filesystem>
#include <set>

#include "sdmvs/core/error.h"
#include "sdmvs/io/colmap_model.h"
#include "sdmvs/util/atomic_file.h"

namespace fs = std::filesystem;

namespace sdmvs {
namespace {

bool SameFolder(const std::string& a, const std::string& b) {
  std::error_code ec;
  const bool same = fs::equivalent(a, b, ec);
  return !ec && same;
}

bool HasModel(const std::string& dir) {
  std::error_code ec;
  return fs::is_regular_file(dir + "/cameras.bin", ec) || fs::is_regular_file(dir + "/cameras.txt", ec);
}

// The folder every view's name is relative to, or "" when the views disagree (COLMAP looks
// each image up as images/<name>, so one folder must hold them all).
std::string CommonImagesFolder(const Model& model) {
  std::string folder;
  for (const View& view : model.views) {
    const std::string& path = view.path;
    const std::string& name = view.name;
    if (path.size() <= name.size() + 1 ||
        path.compare(path.size() - name.size(), name.size(), name) != 0 ||
        path[path.size() - name.size() - 1] != '/') {
      return "";
    }
    const std::string here = path.substr(0, path.size() - name.size() - 1);
    if (folder.empty()) folder = here;
    if (here != folder) return "";
  }
  return folder;
}

// <link> -> <target>, made under a temporary name and renamed over an older link, so that the
// link is never missing or half made. A real folder at <link> (the user's) is left alone.
std::string LinkFolder(const std::string& link, const std::string& target) {
  std::error_code ec;
  const fs::path absolute = fs::absolute(target, ec).lexically_normal();
  if (ec) throw Error("cannot resolve the images folder '" + target + "': " + ec.message());
  const fs::file_status status = fs::symlink_status(link, ec);
  if (fs::exists(status) && !fs::is_symlink(status)) {
    if (SameFolder(link, target)) return "kept (the images themselves)";
    return "kept ('" + link + "' exists and is not a link; COLMAP reads its images from it)";
  }
  if (fs::is_symlink(status) && fs::read_symlink(link, ec) == absolute) {
    return "linked to " + absolute.string();
  }
  const std::string tmp = link + ".tmp." + std::to_string(::getpid());
  fs::remove(tmp, ec);
  fs::create_directory_symlink(absolute, tmp, ec);
  if (ec) throw Error("cannot link '" + link + "' to the images folder: " + ec.message());
  fs::rename(tmp, link, ec);
  if (ec) {
    std::error_code ignored;
    fs::remove(tmp, ignored);
    throw Error("cannot link '" + link + "' to the images folder: " + ec.message());
  }
  return "linked to " + absolute.string();
}

// The model with its views in the input file's order (View::file_order) and the cameras at the
// images' resolution (COLMAP scales them to the maps' size itself): the written model's image
// order is then the one fused.ply.vis indices follow.
Model InFileOrder(const Model& model, const std::vector<Camera>& input_cameras) {
  const size_t n = model.views.size();
  std::vector<int> position(n);
  std::vector<bool> taken(n, false);
  bool permutation = true;
  for (size_t i = 0; i < n; ++i) {
    const int order = model.views[i].file_order;
    position[i] = order >= 0 ? order : static_cast<int>(i);
    if (position[i] >= static_cast<int>(n) || taken[position[i]]) permutation = false;
    if (permutation) taken[position[i]] = true;
  }
  if (!permutation) {
    for (size_t i = 0; i < n; ++i) position[i] = static_cast<int>(i);
  }
  Model out;
  out.views.resize(n);
  for (size_t i = 0; i < n; ++i) {
    View view = model.views[i];
    if (i < input_cameras.size()) view.camera = input_cameras[i];
    view.file_order = position[i];
    out.views[position[i]] = std::move(view);
  }
  out.points = model.points;
  for (SparsePoint& point : out.points) {
    for (int& v : point.views) v = position[v];
  }
  return out;
}

}  // namespace

std::string ColmapWorkspaceReport::Describe() const {
  return "COLMAP workspace: " + fusion_cfg + ", patch-match.cfg; sparse/ " + sparse +
         "; images/ " + images +
         (complete ? std::string(" (colmap stereo_fusion --workspace_path reads it)") : "");
}

ColmapWorkspaceReport WriteColmapDenseWorkspace(const Workspace& workspace) {
  const Model& model = workspace.model;
  const std::string root = workspace.output_root.empty() ? "." : workspace.output_root;
  ColmapWorkspaceReport report;
  report.fusion_cfg = (fs::path(root) / "stereo" / "fusion.cfg").string();
  report.patch_match_cfg = (fs::path(root) / "stereo" / "patch-match.cfg").string();

  // Views without sources have no maps; COLMAP would skip them with a warning.
  WriteFileAtomically(report.patch_match_cfg, [&](std::ostream& out) {
    for (const Problem& problem : workspace.problems) {
      if (problem.srcs.empty()) continue;
      out << model.views[problem.ref].name << "\n";
      for (size_t k = 0; k < problem.srcs.size(); ++k) {
        out << (k ? ", " : "") << model.views[problem.srcs[k]].name;
      }
      out << "\n";
    }
  });
  WriteFileAtomically(report.fusion_cfg, [&](std::ostream& out) {
    for (const Problem& problem : workspace.problems) {
      if (!problem.srcs.empty()) out << model.views[problem.ref].name << "\n";
    }
  });

  const bool in_place = SameFolder(root, workspace.root);
  const std::string sparse = (fs::path(root) / "sparse").string();
  const std::string images = (fs::path(root) / "images").string();
  const std::string images_folder = CommonImagesFolder(model);
  if (in_place && workspace.format != "colmap") {
    // A sparse/ folder would make the next run read this MVSNet / Middlebury folder as COLMAP.
    report.sparse = "not written (in place in a " + workspace.format +
                    " folder; --output_path gives a full COLMAP workspace)";
    report.images = "not linked";
    return report;
  }
  if (in_place && HasModel(sparse)) {
    report.sparse = "kept (the input workspace's own)";
  } else {
    WriteColmapModelBinary(InFileOrder(model, workspace.input_cameras), sparse);
    // A text model left beside it would be read by nobody, but could mislead a reader.
    std::error_code ignored;
    for (const char* stale : {"cameras.txt", "images.txt", "points3D.txt"}) {
      fs::remove(fs::path(sparse) / stale, ignored);
    }
    report.sparse = "written (" + std::to_string(model.views.size()) + " images, " +
                    std::to_string(model.points.size()) + " points)";
  }
  if (images_folder.empty()) {
    report.images = "not linked (the image names are not relative to one folder)";
    return report;
  }
  report.images = LinkFolder(images, images_folder);
  report.complete = true;
  return report;
}

}  // namespace sdmvs
