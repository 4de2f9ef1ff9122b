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

const Image& ImageCache::Get(int view) {
  auto it = images_.find(view);
  if (it != images_.end()) return it->second;
  const View& v = ws_.model.views[view];
  Image image = LoadImage(v.path);
  if (image.width != v.camera.width || image.height != v.camera.height) {
    image = ResizeImage(image, v.camera.width, v.camera.height);
  }
  return images_.emplace(view, std::move(image)).first->second;
}

const DenseMap& PassMapCache::Get(int view) {
  auto it = maps_.find(view);
  if (it != maps_.end()) return it->second;
  const std::string path = IntermediateMapPath(ws_, view, pass_);
  if (!fs::exists(path)) {
    throw Error("view '" + ws_.model.views[view].name + "' has no pass-" + std::to_string(pass_) +
                " maps (" + path + "); when sharding with --views, run every shard's earlier passes first");
  }
  DenseMap map = ReadDenseMap(path);
  const Camera& c = ws_.model.views[view].camera;
  Require(map.width == c.width && map.height == c.height && map.channels == 5,
          "'" + path + "' does not match view '" + ws_.model.views[view].name +
              "' (stale output from another --max_image_size? use --overwrite)");
  return maps_.emplace(view, std::move(map)).first->second;
}

PassInputs::PassInputs(const Workspace& ws, const PatchMatchOptions& options,
                       const SegmentationOptions& segmentation)
    : ws_(ws), options_(options), segmentation_(segmentation), images_(ws) {
  if (options.UsesInstanceMasks()) {
    segmentation_.Check();
    segmentation_.method = ResolveSegmentationMethod(ws.root, ws.model.views, segmentation_);
  }
}

PatchMatchInput PassInputs::Input(int view, int pass, PassMapCache* previous) {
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
  if (options_.UsesInstanceMasks()) {
    auto it = labels_.find(view);
    if (it == labels_.end()) {
      it = labels_.emplace(view, InstanceMaskForView(ws_.root, v, images_.Get(view), segmentation_)).first;
    }
    in.labels = &it->second;
  }
  if (pass > 0) in.init = &previous->Get(view);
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
      it = em_pixels_.emplace(view, ReliablePixels(images_.Get(view), v.camera, src_images, src_cams, em)).first;
    }
    in.em_pixels = &it->second;
  }
  for (int s : problem.srcs) {
    PatchMatchView src;
    src.camera = ws_.model.views[s].camera;
    src.gray = images_.Get(s).gray.data();
    if (pass > 0) src.depth = &previous->Get(s);
    in.sources.push_back(src);
  }
  return in;
}

}  // namespace sdmvs
