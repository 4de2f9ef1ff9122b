#include "mvs/depth/pass_inputs.h"

#include <cmath>
#include <filesystem>

#include "sdmvs/core/error.h"
#include "sdmvs/io/dense_map_io.h"
#include "sdmvs/mvs/depth/depth_stage.h"
#include "sdmvs/mvs/em/em_weights.h"
#include "sdmvs/mvs/depth/plane_upsampling.h"
#include "sdmvs/mvs/em/reliable_pixels.h"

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

Camera PassCamera(const Workspace& ws, int view, int pass, const PatchMatchOptions& options) {
  const Camera& camera = ws.model.views[view].camera;
  const std::array<int, 2> size = PassSize(camera.width, camera.height, pass, options);
  return size[0] == camera.width && size[1] == camera.height ? camera : camera.Resized(size[0], size[1]);
}

std::array<int, 2> PassSize(int width, int height, int pass, const PatchMatchOptions& options) {
  if (pass > 0 || options.PhotometricScale() <= 1) return {width, height};
  const double s = options.PhotometricScale();
  return {std::max(1, static_cast<int>(std::lround(width / s))),
          std::max(1, static_cast<int>(std::lround(height / s)))};
}

DenseMap LoadPriorMap(const Workspace& ws, int view, const PatchMatchOptions& options) {
  const std::string path = PriorMapPath(ws, view);
  if (!fs::exists(path)) {
    throw Error("view '" + ws.model.views[view].name + "' has no planar prior (" + path +
                "); its photometric pass ran without --PatchMatch.planar_prior: use --overwrite");
  }
  DenseMap map = ReadDenseMap(path);
  const Camera c = PassCamera(ws, view, 0, options);
  Require(map.width == c.width && map.height == c.height && map.channels == 4,
          "'" + path + "' does not match view '" + ws.model.views[view].name + "' (use --overwrite)");
  const Camera& working = ws.model.views[view].camera;
  if (c.width != working.width || c.height != working.height) map = UpsamplePlaneMaps(map, c, working);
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

DenseMap LoadPassMaps(const Workspace& ws, int view, int pass, const PatchMatchOptions& options,
                      const Camera& camera) {
  const std::string path = IntermediateMapPath(ws, view, pass);
  if (!fs::exists(path)) {
    throw Error("view '" + ws.model.views[view].name + "' has no pass-" + std::to_string(pass) +
                " maps (" + path +
                "); when sharding with --views, run every shard's earlier passes first");
  }
  DenseMap map = ReadDenseMap(path);
  const Camera c = PassCamera(ws, view, pass, options);
  Require(map.width == c.width && map.height == c.height && map.channels == 5,
          "'" + path + "' does not match view '" + ws.model.views[view].name +
              "' (stale output from another --max_image_size or --PatchMatch.photometric_scale? "
              "use --overwrite)");
  if (c.width != camera.width || c.height != camera.height) map = UpsamplePlaneMaps(map, c, camera);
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
      options_(ResolvePhotometricScale(ws.model, options)),
      segmentation_(segmentation),
      images_(CacheCapacity(ws), [&ws](int view) { return LoadViewImage(ws, view); }),
      coarse_images_(CacheCapacity(ws),
                     [this](int view) {
                       const Camera c = PassCamera(ws_, view, 0, options_);
                       return ResizeImage(images_.Get(view), c.width, c.height);
                     }),
      labels_(CacheCapacity(ws), [this](int view) {
        return InstanceMaskForView(ws_.root, ws_.model.views[view], images_.Get(view),
                                   segmentation_);
      }),
      sift_(CacheCapacity(ws), [this](int view) {
        return DetectSiftFeatures(images_.Get(view), EmOptions().max_features);
      }) {
  if (options.UsesInstanceMasks()) {
    segmentation_.Check();
    segmentation_.method = ResolveSegmentationMethod(ws.root, ws.model.views, segmentation_);
  }
}

void PassInputs::StartPass(int pass) {
  const Workspace& ws = ws_;
  pass_ = pass;
  const PatchMatchOptions& options = options_;
  // The reference reads all five channels of its own previous maps, once per pass; a source
  // only the depth, from many references: the sources' cache keeps depths alone (a fifth of
  // the memory: on the temple 20 MB instead of 98 MB).
  previous_ = std::make_unique<RecentViews<DenseMap>>(2, [&ws, &options, pass](int view) {
    return LoadPassMaps(ws, view, pass - 1, options, PassCamera(ws, view, pass, options));
  });
  previous_depths_ = std::make_unique<RecentViews<DenseMap>>(CacheCapacity(ws), [&ws, &options, pass](int view) {
    const DenseMap maps = LoadPassMaps(ws, view, pass - 1, options, PassCamera(ws, view, pass, options));
    DenseMap depth(maps.width, maps.height, 1);
    std::copy(maps.Plane(0), maps.Plane(0) + static_cast<size_t>(maps.width) * maps.height, depth.data.begin());
    return depth;
  });
}

PatchMatchInput PassInputs::Input(int view, int pass) {
  if (pass != pass_ || !previous_) StartPass(pass);
  const View& v = ws_.model.views[view];
  const Problem& problem = ws_.problems[view];
  PatchMatchInput in;
  in.view_id = static_cast<uint32_t>(view);
  in.pass = pass;
  in.geometric = options_.IsGeometricPass(pass);
  in.depth_min = problem.depth_min;
  in.depth_max = problem.depth_max;
  // The coarse photometric pass (photometric_scale > 1) reads its own, smaller images and
  // masks; the masks are the working-size ones resampled, so that both sizes see one
  // segmentation.
  const auto pass_gray = [&](int index, const Camera& camera) {
    const bool coarse = camera.width != ws_.model.views[index].camera.width ||
                        camera.height != ws_.model.views[index].camera.height;
    return coarse ? coarse_images_.Get(index).gray.data() : images_.Get(index).gray.data();
  };
  in.ref.camera = PassCamera(ws_, view, pass, options_);
  in.ref.gray = pass_gray(view, in.ref.camera);
  if (options_.ForPass(in.geometric).UsesInstanceMasks()) {
    in.labels = &labels_.Get(view);
    if (in.labels->width != in.ref.camera.width || in.labels->height != in.ref.camera.height) {
      coarse_labels_ = ResampleLabels(*in.labels, in.ref.camera.width, in.ref.camera.height);
      in.labels = &coarse_labels_;
    }
  }
  if (pass > 0) in.init = &previous_->Get(view);
  if (pass > 0 && options_.planar_prior) {
    prior_ = LoadPriorMap(ws_, view, options_);
    in.prior = &prior_;
  }
  if (options_.em == "on" && in.geometric) {
    auto it = em_pixels_.find(view);
    if (it == em_pixels_.end()) {
      // Features from the cache: a view is the source of several references, and SIFT on a
      // 640 x 480 image takes ~60 ms (11 detections per temple view before).
      std::vector<const SiftFeatures*> src_features;
      std::vector<Camera> src_cams;
      for (int s : problem.srcs) {
        src_features.push_back(&sift_.Get(s));
        src_cams.push_back(ws_.model.views[s].camera);
      }
      EmOptions em;
      em.eta = options_.em_eta;
      const SiftFeatures& ref_features = sift_.Get(view);
      it = em_pixels_
               .emplace(view, ReliablePixels(ReliableMatches(ref_features, v.camera, src_features,
                                                             src_cams, em),
                                             ref_features.width, ref_features.height))
               .first;
    }
    in.em_pixels = &it->second;
  }
  for (int s : problem.srcs) {
    PatchMatchView src;
    src.camera = PassCamera(ws_, s, pass, options_);
    src.gray = pass_gray(s, src.camera);
    if (in.geometric) src.depth = &previous_depths_->Get(s);
    in.sources.push_back(src);
  }
  return in;
}

}  // namespace sdmvs
