// report.html of `sdmvs run`: one self-contained page (every picture a PNG data: URI, no
// script or style from elsewhere) to look at a run before opening a viewer: the run's
// settings and timings, per view the image, depth and normal previews and the share of its
// pixels with a depth, and renderings of the fused cloud from some of the cameras
// (sdmvs/render/point_splatter.h). The page sets data-images, data-images-loaded and
// data-errors on <body> once it has loaded, so that a headless browser can check it.
#pragma once
#include <nlohmann/json.hpp>

#include <string>

#include "sdmvs/io/workspace.h"

namespace sdmvs {

struct HtmlReportOptions {
  int thumbnail_width = 240;  // pixels: the image, depth and normal previews of each view
  int render_width = 480;     // pixels: each rendering of the cloud
  int renders = 3;            // cameras the cloud is rendered from, spread over the views

  void Check() const;  // throws Error naming the field
};

// Writes `path` atomically. `run` is sdmvs-report.json's content (version, command, device,
// seconds, points, fused_path ...), `options_ini` the options in force (run.info),
// `map_kind` the maps shown (geometric | photometric). Views without maps say so.
void WriteHtmlReport(const std::string& path, const Workspace& workspace, const nlohmann::json& run,
                     const std::string& options_ini, const std::string& map_kind,
                     const HtmlReportOptions& options = HtmlReportOptions());

}  // namespace sdmvs
