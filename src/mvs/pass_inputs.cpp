#include "mvs/pass_inputs.h"

#include <filesystem>

#include "sdmvs/core/error.h"
#include "sdmvs/io/dense_map_io.h"
#include "sdmvs/mvs/em_weights.h"
#include "sdmvs/mvs/reliable_pixels.h"

namespace fs = std::filesystem;

namespace sdmvs {

std::string IntermediateMapPath(const Workspace& ws, int view, int pass) {
  return (fs::path(ws.output_root) / "stereo" / "intermediate" /
          (ws.model.views[view].name + ".pass" + std::to_string(pass) + ".bin"))
      .string();
}

std::string PriorMapPath(const Workspace& ws, int view) {
  return (fs::path(ws.output_root) / "stereo" / "intermediate" / (ws.model.views[view].name + ".prior.bin"))
      .string();
}

DenseMap LoadPriorMap(const Workspace& ws, int view) {
  const std::string path = PriorMapPath(ws, view);
  if (!fs::exists(path)) {
    throw Error("view '" + ws.model.views[view].name + "' has no planar prior (" + path +
                "); its photometric pass ran without --PatchMatch.planar_prior: use --overwrite");
  }
  DenseMap map = ReadDenseMap(path);
  const Camera& c = ws.model.views[view].camera;
  Require(map.width == c.width && map.height == c.height && map.channels == 4,
          "'" + path + "' does not match view '" + ws.model.views[view].name + "' (use --overwrite)");
  return map;
}

Image LoadViewImage(const Workspace& ws, int view) {
  const View& v = ws.model.views[view];
  Image image = LoadImage(v.path);
  if (image.width != v.camera.width || image.height != v.camera.height) {
    image = ResizeImage(image, v.camera.width, v.camera.height);
  }
  return image;
}

DenseMap LoadPassMaps(const Workspace& ws, int view, int pass) {
  const std::string path = IntermediateMapPath(ws, view, pass);
  if (!fs::exists(path)) {
    throw Error("view '" + ws.model.views[view].name + "' has no pass-" + std::to_string(pass) +
                " maps (" + path +
                "); when sharding with --views, run every shard's earlier passes first");
  }
  DenseMap map = ReadDenseMap(path);
  const Camera& c = ws.model.views[view].camera;
  Require(map.width == c.width && map.height == c.height && map.channels == 5,
          "'" + path + "' does not match view '" + ws.model.views[view].name +
              "' (stale output from another --max_image_size? use --overwrite)");
  return map;
}

size_t CacheCapacity(const Workspace& ws) {
  size_t max_sources = 0;
  for (const Problem& problem : ws.problems) {
    max_sources = std::max(max_sources, problem.srcs.size());
  }
  return 2 * (max_sources + 1);
}

PassInputs::PassInputs(const Workspace& ws, const PatchMatchOptions& options,
                       const SegmentationOptions& segmentation)
    : ws_(ws),
      options_(options),
      segmentation_(segmentation),
      images_(CacheCapacity(ws), [&ws](int view) { return LoadViewImage(ws, view); }),
      labels_(CacheCapacity(ws), [this](int view) {
        return InstanceMaskForView(ws_.root, ws_.model.views[view], images_.Get(view),
                                   segmentation_);
      }) {
  if (options.UsesInstanceMasks()) {
    segmentation_.Check();
    segmentation_.method = ResolveSegmentationMethod(ws.root, ws.model.views, segmentation_);
  }
}

void PassInputs::StartPass(int pass) {
  const Workspace& ws = ws_;
  pass_ = pass;
  previous_ = std::make_unique<RecentViews<DenseMap>>(
      CacheCapacity(ws), [&ws, pass](int view) { return LoadPassMaps(ws, view, pass - 1); });
}

PatchMatchInput PassInputs::Input(int view, int pass) {
  if (pass != pass_ || !previous_) StartPass(pass);
  const View& v = ws_.model.views[view];
  const Problem& problem = ws_.problems[view];
  PatchMatchInput in;
  in.view_id = static_cast<uint32_t>(view);
  in.pass = pass;
  in.geometric = pass > 0;
  in.depth_min = problem.depth_min;
  in.depth_max = problem.depth_max;
  in.ref.camera = v.camera;
  in.ref.gray = images_.Get(view).gray.data();
  if (options_.ForPass(pass > 0).UsesInstanceMasks()) in.labels = &labels_.Get(view);
  if (pass > 0) in.init = &previous_->Get(view);
  if (pass > 0 && options_.planar_prior) {
    prior_ = LoadPriorMap(ws_, view);
    in.prior = &prior_;
  }
  if (options_.em == "on" && pass > 0) {
    auto it = em_pixels_.find(view);
    if (it == em_pixels_.end()) {
      std::vector<const Image*> src_images;
      std::vector<Camera> src_cams;
      for (int s : problem.srcs) {
        src_images.push_back(&images_.Get(s));
        src_cams.push_back(ws_.model.views[s].camera);
      }
      EmOptions em;
      em.eta = options_.em_eta;
      it = em_pixels_
               .emplace(view, ReliablePixels(images_.Get(view), v.camera, src_images, src_cams, em))
               .first;
    }
    in.em_pixels = &it->second;
  }
  for (int s : problem.srcs) {
    PatchMatchView src;
    src.camera = ws_.model.views[s].camera;
    src.gray = images_.Get(s).gray.data();
    if (pass > 0) src.depth = &previous_->Get(s);
    in.sources.push_back(src);
  }
  return in;
}

}  // namespace sdmvs
