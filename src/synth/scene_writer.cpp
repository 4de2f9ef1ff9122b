// WriteSyntheticScene: a COLMAP text workspace plus masks and ground truth, every file
// written atomically.
#include <filesystem>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <ostream>

#include "sdmvs/core/error.h"
#include "sdmvs/io/colmap_model.h"
#include "sdmvs/io/dense_map_io.h"
#include "sdmvs/io/ply.h"
#include "sdmvs/synth/synthetic_scene.h"
#include "sdmvs/util/atomic_file.h"

namespace fs = std::filesystem;

namespace sdmvs {
namespace {

void MakeFolder(const fs::path& dir) {
  std::error_code error;
  fs::create_directories(dir, error);
  if (error || !fs::is_directory(dir)) {
    throw Error("cannot create folder '" + dir.string() + "': " +
                (error ? error.message() : std::string("not a folder")));
  }
}

void WritePng(const fs::path& path, const cv::Mat& image) {
  std::vector<uchar> bytes;
  bool ok = false;
  try {
    ok = cv::imencode(".png", image, bytes, {cv::IMWRITE_PNG_COMPRESSION, 9});
  } catch (const cv::Exception& e) {
    throw Error("cannot encode PNG '" + path.string() + "': " + e.what());
  }
  if (!ok) throw Error("cannot encode PNG '" + path.string() + "'");
  WriteFileAtomically(path.string(), [&](std::ostream& out) {
    out.write(reinterpret_cast<const char*>(bytes.data()),
              static_cast<std::streamsize>(bytes.size()));
  });
}

cv::Mat ToBgr(const SynthView& view) {
  const int w = view.camera.width, h = view.camera.height;
  cv::Mat bgr(h, w, CV_8UC3);
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      const uint8_t* rgb = &view.rgb[3 * (static_cast<size_t>(y) * w + x)];
      bgr.at<cv::Vec3b>(y, x) = cv::Vec3b(rgb[2], rgb[1], rgb[0]);
    }
  }
  return bgr;
}

cv::Mat ToLabelImage(const SynthView& view) {
  const int w = view.camera.width, h = view.camera.height;
  cv::Mat labels(h, w, CV_16UC1);
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) labels.at<uint16_t>(y, x) = view.labels[static_cast<size_t>(y) * w + x];
  }
  return labels;
}

}  // namespace

void WriteSyntheticScene(const SynthScene& scene, const std::string& dir) {
  WriteSyntheticScene(scene, dir, SynthWriteOptions());
}

void WriteSyntheticScene(const SynthScene& scene, const std::string& dir,
                         const SynthWriteOptions& options) {
  const int num_views = static_cast<int>(scene.views.size());
  options.Check(num_views);
  const fs::path root(dir);
  for (const char* sub : {"images", "masks", "sparse", "gt"}) MakeFolder(root / sub);

  for (const SynthView& view : scene.views) {
    const size_t pixels = static_cast<size_t>(view.camera.width) * view.camera.height;
    Require(view.rgb.size() == 3 * pixels && view.labels.size() == pixels,
            "synthetic view '" + view.name + "' has inconsistent image sizes");
    WritePng(root / "images" / view.name, ToBgr(view));
    // DESIGN.md §2 / COLMAP mask_path: the mask of image <name> is masks/<name>.png.
    WritePng(root / "masks" / (view.name + ".png"), ToLabelImage(view));
  }
  for (const int i : options.SelectedViews(num_views)) {
    const SynthView& view = scene.views[i];
    WriteDenseMap((root / "gt" / (view.name + ".depth.bin")).string(), view.depth);
    if (options.gt_normals) {
      WriteDenseMap((root / "gt" / (view.name + ".normal.bin")).string(), view.normal);
    }
  }

  PointCloud cloud;
  cloud.points = scene.surface_points;
  cloud.normals = scene.surface_normals;
  cloud.colors = scene.surface_colors;
  WritePly((root / "gt" / "surface.ply").string(), cloud);
  WriteFileAtomically((root / "gt" / "labels.txt").string(), [&](std::ostream& out) {
    out << "# instance id, name (label maps: masks/<image name>.png, 16-bit)\n";
    for (size_t id = 0; id < scene.label_names.size(); ++id) {
      out << id << " " << scene.label_names[id] << "\n";
    }
  });
  WriteColmapModelText(scene.model, (root / "sparse").string());
}

}  // namespace sdmvs
