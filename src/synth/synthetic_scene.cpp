// RenderSyntheticScene: geometry + cameras -> rendered views, GT surface and sparse points.
#include "sdmvs/synth/synthetic_scene.h"

#include <cstdio>

#include "synth/camera_rig.h"
#include "synth/gt_sampling.h"
#include "synth/renderer.h"
#include "synth/scene_geometry.h"

namespace sdmvs {

SynthScene RenderSyntheticScene(const SynthOptions& options) {
  options.Check();
  const synth::SceneGeometry geometry = synth::BuildSceneGeometry(
      options.scene, options.seed, options.weak_texture, options.backdrop);
  const std::vector<Camera> cameras = synth::MakeRingCameras(options);

  SynthScene scene;
  scene.label_names = geometry.label_names;
  for (size_t i = 0; i < cameras.size(); ++i) {
    SynthView view = synth::RenderView(geometry, cameras[i], options.supersample);
    char name[32];
    // Two digits up to 100 views, three beyond: names sort in view order either way.
    std::snprintf(name, sizeof(name), "view_%0*d.png", cameras.size() > 100 ? 3 : 2,
                  static_cast<int>(i));
    view.name = name;
    View model_view;
    model_view.name = view.name;
    model_view.path = "images/" + view.name;
    model_view.camera = view.camera;
    scene.model.views.push_back(model_view);
    scene.views.push_back(std::move(view));
  }

  // Independent streams, so changing one count does not move the other set of points.
  synth::SplitMix64 surface_rng(synth::MixBits(options.seed ^ 0x5375726661636531ULL));
  synth::SplitMix64 sparse_rng(synth::MixBits(options.seed ^ 0x5370617273653032ULL));
  const synth::SurfaceSamples surface = synth::SampleVisibleSurface(
      geometry, cameras, options.gt_surface_points, 1, surface_rng);
  for (size_t i = 0; i < surface.points.size(); ++i) {
    scene.surface_points.push_back(surface.points[i].cast<float>());
    scene.surface_normals.push_back(surface.normals[i].cast<float>());
  }
  scene.surface_colors = surface.colors;
  scene.surface_labels = surface.labels;
  scene.visible_surface_area = surface.visible_area;
  scene.model.points = synth::ToSparsePoints(synth::SampleVisibleSurface(
      geometry, cameras, options.num_sparse_points, 2, sparse_rng));
  return scene;
}

}  // namespace sdmvs
