// sky_share: how much sky a fused cloud holds (sdmvs/eval/sky_share.h): the share of points
// that are sky-coloured and beyond their reference view's sparse far depth, and, for a
// synthetic scene with gt/, the share whose reference pixel sees no surface.
//
//   sky_share <workspace> [--output_path <out>] [--cloud <ply>] [--gt <folder>]
//             [--max_image_size N] [--min_value 0.55] [--max_saturation 0.25]
//
// The cloud defaults to <out>/fused.ply (with fused.ply.vis), the GT to <workspace>/gt when it
// exists. Prints one JSON line on stdout and the summary on stderr.
#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <filesystem>
#include <iostream>

#include "sdmvs/eval/sky_share.h"
#include "sdmvs/io/ply.h"
#include "sdmvs/io/workspace.h"

int main(int argc, char** argv) {
  CLI::App app("sky_share: sky points in a fused cloud");
  std::string workspace_path, cloud_path, gt_dir;
  sdmvs::WorkspaceOptions workspace_options;
  sdmvs::SkyShareOptions options;
  app.add_option("workspace", workspace_path, "workspace folder")->required();
  app.add_option("--output_path", workspace_options.output_path, "where fused.ply is");
  app.add_option("--cloud", cloud_path, "cloud (default <output>/fused.ply)");
  app.add_option("--gt", gt_dir, "GT depth maps (default <workspace>/gt if present)");
  app.add_option("--max_image_size", workspace_options.max_image_size, "as for the run");
  app.add_option("--min_value", options.min_value, "sky colour: HSV value at least")->capture_default_str();
  app.add_option("--max_saturation", options.max_saturation, "sky colour: HSV saturation at most")
      ->capture_default_str();
  CLI11_PARSE(app, argc, argv);
  try {
    workspace_options.roi = "none";
    const sdmvs::Workspace workspace = sdmvs::LoadWorkspace(workspace_path, workspace_options);
    if (cloud_path.empty()) cloud_path = workspace.FusedPath();
    if (gt_dir.empty() && std::filesystem::is_directory(workspace_path + "/gt")) {
      gt_dir = workspace_path + "/gt";
    }
    sdmvs::PointCloud cloud = sdmvs::ReadPly(cloud_path);
    cloud.visibility = sdmvs::ReadPlyVisibility(cloud_path + ".vis");
    const sdmvs::SkyShare share = sdmvs::MeasureSkyShare(workspace, cloud, gt_dir, options);
    nlohmann::json line = {{"bench", "sky_share"},
                           {"cloud", cloud_path},
                           {"points", share.points},
                           {"sky_coloured", share.sky_coloured},
                           {"beyond_sparse", share.beyond_sparse},
                           {"sky_coloured_beyond", share.sky_coloured_beyond},
                           {"sky_share", share.Share(share.sky_coloured_beyond)}};
    if (share.gt_sky >= 0) {
      line["gt_sky"] = share.gt_sky;
      line["gt_surface"] = share.gt_surface;
      line["gt_sky_share"] = share.Share(static_cast<size_t>(share.gt_sky));
    }
    std::cout << line.dump() << std::endl;
    std::cerr << cloud_path << ": " << share.Describe() << "\n";
  } catch (const std::exception& e) {
    std::cerr << "error: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
