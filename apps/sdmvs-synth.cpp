// sdmvs-synth: renders a synthetic scene with exact ground truth and writes it as a COLMAP
// workspace (images/, sparse/, masks/, gt/). Options mirror sdmvs::SynthOptions 1:1.
#include <CLI/CLI.hpp>
#include <algorithm>
#include <chrono>
#include <exception>
#include <iostream>
#include <limits>

#include "sdmvs/core/error.h"
#include "sdmvs/synth/synthetic_scene.h"

int main(int argc, char** argv) {
  sdmvs::SynthOptions options;
  sdmvs::SynthWriteOptions write_options;
  std::string output_dir;
  bool quiet = false;

  CLI::App app{"sdmvs-synth: synthetic multi-view scene with exact ground truth"};
  app.add_option("output_dir", output_dir, "workspace folder to write (created)")->required();
  app.add_option("--scene", options.scene, "textured | textureless")
      ->check(CLI::IsMember({"textured", "textureless"}))
      ->capture_default_str();
  app.add_option("--backdrop", options.backdrop,
                 "room (closed) | sky (no ceiling, low walls, an untextured sky above them)")
      ->capture_default_str();
  app.add_option("--num_views", options.num_views, "cameras on the arc")->capture_default_str();
  app.add_option("--width", options.width, "image width, pixels")->capture_default_str();
  app.add_option("--height", options.height, "image height, pixels")->capture_default_str();
  app.add_option("--focal", options.focal, "focal length, pixels; 0 = 0.9 * width")
      ->capture_default_str();
  app.add_option("--num_sparse_points", options.num_sparse_points,
                 "sparse points (seen by >= 2 views) in sparse/points3D.txt")
      ->capture_default_str();
  app.add_option("--gt_surface_points", options.gt_surface_points,
                 "points of gt/surface.ply (area-uniform over the visible surface)")
      ->capture_default_str();
  app.add_option("--seed", options.seed, "texture and sampling seed")->capture_default_str();
  app.add_option("--supersample", options.supersample, "rays per pixel per axis (box filter)")
      ->capture_default_str();
  app.add_option("--weak_texture", options.weak_texture,
                 "relative albedo variation on untextured surfaces (0 = exactly constant)")
      ->capture_default_str();
  app.add_option("--view_spacing", options.view_spacing,
                 "degrees between neighbouring cameras (whole arc <= 120)")
      ->capture_default_str();
  app.add_option("--ring_radius", options.ring_radius,
                 "horizontal camera distance from the look-at point, scene units")
      ->capture_default_str();
  app.add_option("--camera_height", options.camera_height, "mean camera height, scene units")
      ->capture_default_str();
  app.add_option("--camera_height_step", options.camera_height_step,
                 "odd views sit this much higher than even ones, scene units")
      ->capture_default_str();
  app.add_option("--gt_views", write_options.gt_views,
                 "views with gt depth/normal maps: all | none | list like 0,4")
      ->capture_default_str();
  app.add_option("--gt_normals", write_options.gt_normals, "write gt/<name>.normal.bin too")
      ->capture_default_str();
  app.add_flag("--quiet", quiet, "print only where the scene was written");

  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    std::cerr << "sdmvs-synth: error: " << e.what() << " (see --help)" << std::endl;
    return 2;
  }

  try {
    options.Check();
    write_options.Check(options.num_views);
    if (!quiet) {
      options.Print();
      write_options.Print();
    }
    const auto start = std::chrono::steady_clock::now();
    const sdmvs::SynthScene scene = sdmvs::RenderSyntheticScene(options);
    const double render_s =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    sdmvs::WriteSyntheticScene(scene, output_dir, write_options);
    if (!quiet) {
      float depth_min = std::numeric_limits<float>::infinity(), depth_max = 0;
      for (const sdmvs::SynthView& view : scene.views) {
        for (const float d : view.depth.data) {
          if (d > 0) {
            depth_min = std::min(depth_min, d);
            depth_max = std::max(depth_max, d);
          }
        }
      }
      std::cout << "rendered " << scene.views.size() << " views of " << options.width << "x"
                << options.height << " in " << render_s << " s; GT depth " << depth_min
                << " .. " << depth_max << "; " << scene.model.points.size()
                << " sparse points; " << scene.surface_points.size()
                << " GT surface points over a visible area of " << scene.visible_surface_area
                << " units^2\n";
    }
    std::cout << "wrote synthetic " << options.scene << " scene to " << output_dir << std::endl;
  } catch (const std::exception& e) {
    std::cerr << "sdmvs-synth: error: " << e.what() << std::endl;
    return 1;
  }
  return 0;
}
