#include "pipeline/html_report.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <iomanip>
#include <set>
#include <sstream>

#include "sdmvs/core/error.h"
#include "sdmvs/core/image.h"
#include "sdmvs/io/dense_map_io.h"
#include "sdmvs/io/depth_export.h"
#include "sdmvs/io/ply.h"
#include "sdmvs/render/point_splatter.h"
#include "sdmvs/util/atomic_file.h"
#include "util/base64.h"

namespace sdmvs {
namespace {

std::string Escape(const std::string& text) {
  std::string out;
  out.reserve(text.size());
  for (char c : text) {
    switch (c) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '"': out += "&quot;"; break;
      default: out += c;
    }
  }
  return out;
}

std::string PngTag(const std::vector<uint8_t>& png, const std::string& alt) {
  return "<img alt=\"" + Escape(alt) + "\" src=\"data:image/png;base64," + Base64(png) + "\">";
}

// Nearest-neighbour reduction to `width` pixels wide (never enlarged): a preview, not a map.
DenseMap Thumbnail(const DenseMap& map, int width) {
  if (map.width <= width) return map;
  const int w = width;
  const int h = std::max(1, static_cast<int>(std::lround(static_cast<double>(map.height) * w / map.width)));
  DenseMap out(w, h, map.channels);
  for (int c = 0; c < map.channels; ++c) {
    for (int y = 0; y < h; ++y) {
      const int sy = std::min(map.height - 1, static_cast<int>((y + 0.5) * map.height / h));
      for (int x = 0; x < w; ++x) {
        const int sx = std::min(map.width - 1, static_cast<int>((x + 0.5) * map.width / w));
        out.At(x, y, c) = map.At(sx, sy, c);
      }
    }
  }
  return out;
}

std::string Fixed(double value, int digits) {
  std::ostringstream out;
  out << std::fixed << std::setprecision(digits) << value;
  return out.str();
}

// One row of the views table.
std::string ViewRow(const Workspace& workspace, int index, const std::string& kind, int width) {
  const View& view = workspace.model.views[index];
  const Problem& problem = workspace.problems[index];
  std::ostringstream row;
  row << "<tr class=\"view\" data-view=\"" << Escape(view.name) << "\"><td><b>" << Escape(view.name)
      << "</b><br>" << problem.srcs.size() << " sources<br>depth range "
      << std::setprecision(4) << problem.depth_min << " – " << problem.depth_max;
  const std::string depth_path = workspace.DepthMapPath(index, kind);
  const std::string normal_path = workspace.NormalMapPath(index, kind);
  std::string depth_cell = "no " + kind + " depth map", normal_cell = "no " + kind + " normal map";
  std::error_code ec;
  if (std::filesystem::exists(depth_path, ec)) {
    const DenseMap depth = ReadDenseMap(depth_path);
    size_t valid = 0;
    for (float d : depth.data) valid += std::isfinite(d) && d > 0;
    const double share = depth.data.empty() ? 0.0 : static_cast<double>(valid) / depth.data.size();
    row << "<br><span class=\"share\">" << Fixed(100 * share, 1) << " % of pixels with a depth</span>";
    depth_cell = PngTag(EncodeDepthPreview(Thumbnail(depth, width), PreviewOptions()), "depth " + view.name);
  }
  if (std::filesystem::exists(normal_path, ec)) {
    normal_cell = PngTag(EncodeNormalPreview(Thumbnail(ReadDenseMap(normal_path), width)),
                         "normals " + view.name);
  }
  Image image = LoadImage(view.path);
  if (image.width > width) {
    image = ResizeImage(image, width,
                        std::max(1, static_cast<int>(std::lround(static_cast<double>(image.height) *
                                                                 width / image.width))));
  }
  row << "</td><td>" << PngTag(EncodeRgbPng(image.width, image.height, image.rgb), "image " + view.name)
      << "</td><td>" << depth_cell << "</td><td>" << normal_cell << "</td></tr>\n";
  return row.str();
}

// Renderings of the cloud from `count` cameras spread evenly over the views.
std::string Renderings(const Workspace& workspace, const std::string& cloud_path, int count,
                       int width) {
  std::error_code ec;
  if (cloud_path.empty() || !std::filesystem::exists(cloud_path, ec)) {
    return "<p>No fused cloud to render.</p>\n";
  }
  const PointCloud cloud = ReadPly(cloud_path);
  if (cloud.points.empty()) return "<p>The fused cloud is empty.</p>\n";
  const int n = static_cast<int>(workspace.model.views.size());
  std::set<int> chosen;
  for (int k = 0; k < count; ++k) {
    chosen.insert(count == 1 ? 0 : static_cast<int>(std::lround(k * (n - 1.0) / (count - 1))));
  }
  std::ostringstream out;
  out << "<div class=\"renders\">\n";
  for (int view : chosen) {
    const Camera& camera = workspace.model.views[view].camera;
    const int height =
        std::max(1, static_cast<int>(std::lround(static_cast<double>(camera.height) * width / camera.width)));
    const SplatImage image = SplatPoints(cloud, camera.Resized(width, height), SplatOptions());
    const std::string name = workspace.model.views[view].name;
    out << "<figure class=\"render\" data-view=\"" << Escape(name) << "\">"
        << PngTag(EncodeRgbPng(image.width, image.height, image.rgb), "fused cloud from " + name)
        << "<figcaption>" << Escape(std::filesystem::path(cloud_path).filename().string())
        << " seen from " << Escape(name) << " (" << image.points_drawn << " points drawn)"
        << "</figcaption></figure>\n";
  }
  out << "</div>\n";
  return out.str();
}

std::string Row(const std::string& key, const std::string& value) {
  return "<tr><th>" + Escape(key) + "</th><td>" + Escape(value) + "</td></tr>\n";
}

std::string JsonText(const nlohmann::json& value) {
  if (value.is_string()) return value.get<std::string>();
  if (value.is_number_float()) return Fixed(value.get<double>(), 2);
  return value.dump();
}

}  // namespace

void HtmlReportOptions::Check() const {
  Require(thumbnail_width >= 16 && thumbnail_width <= 4096,
          "report thumbnail_width " + std::to_string(thumbnail_width) + ": must be in 16..4096 pixels");
  Require(render_width >= 16 && render_width <= 4096,
          "report render_width " + std::to_string(render_width) + ": must be in 16..4096 pixels");
  Require(renders >= 0 && renders <= 16, "report renders " + std::to_string(renders) + ": must be in 0..16");
}

void WriteHtmlReport(const std::string& path, const Workspace& workspace, const nlohmann::json& run,
                     const std::string& options_ini, const std::string& map_kind,
                     const HtmlReportOptions& options) {
  options.Check();
  std::ostringstream html;
  html << "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">\n<title>sdmvs: "
       << Escape(workspace.root) << "</title>\n"
       << "<style>body{font-family:sans-serif;margin:1.5em;color:#222}"
          "table{border-collapse:collapse}td,th{border:1px solid #ccc;padding:4px 8px;"
          "vertical-align:top;text-align:left}img{display:block;max-width:100%}"
          ".renders{display:flex;flex-wrap:wrap;gap:12px}figure{margin:0}"
          "pre{background:#f4f4f4;padding:8px;overflow:auto}</style>\n"
       << "<script>\nwindow.sdmvsErrors = [];\n"
          "window.addEventListener('error', function (e) {\n"
          "  window.sdmvsErrors.push(String(e.message || (e.target && e.target.alt) || 'error'));\n"
          "}, true);\n"
          "window.addEventListener('load', function () {\n"
          "  var images = document.images, loaded = 0;\n"
          "  for (var i = 0; i < images.length; ++i) {\n"
          "    if (images[i].complete && images[i].naturalWidth > 0) ++loaded;\n"
          "  }\n"
          "  document.body.setAttribute('data-images', String(images.length));\n"
          "  document.body.setAttribute('data-images-loaded', String(loaded));\n"
          "  document.body.setAttribute('data-errors', String(window.sdmvsErrors.length));\n"
          "});\n</script>\n</head><body>\n";
  html << "<h1>sdmvs run: " << Escape(workspace.root) << "</h1>\n<table>\n";
  html << Row("version", JsonText(run.value("version", nlohmann::json(""))));
  std::string command;
  if (run.contains("command")) {
    for (const auto& word : run["command"]) command += (command.empty() ? "" : " ") + JsonText(word);
  }
  html << Row("command", command) << Row("device", JsonText(run.value("device", nlohmann::json(""))))
       << Row("workspace", workspace.root + " (" + workspace.format + ", " +
                               std::to_string(workspace.model.views.size()) + " views, " +
                               std::to_string(workspace.model.points.size()) + " sparse points)")
       << Row("output", workspace.output_root)
       << Row("maps shown", map_kind);
  if (run.contains("points") && !run["points"].is_null()) {
    html << Row("fused points", JsonText(run["points"]));
  }
  if (run.contains("seconds")) {
    std::string times;
    for (const auto& [stage, seconds] : run["seconds"].items()) {
      times += (times.empty() ? "" : ", ") + stage + " " + JsonText(seconds) + " s";
    }
    html << Row("seconds", times);
  }
  html << "</table>\n<h2>The fused cloud</h2>\n"
       << Renderings(workspace, run.value("fused_path", std::string()), options.renders,
                     options.render_width)
       << "<h2>Views</h2>\n<table class=\"views\">\n<tr><th>view</th><th>image</th><th>depth ("
       << Escape(map_kind) << ")</th><th>normals</th></tr>\n";
  for (int i = 0; i < static_cast<int>(workspace.model.views.size()); ++i) {
    html << ViewRow(workspace, i, map_kind, options.thumbnail_width);
  }
  html << "</table>\n<h2>Settings</h2>\n<p>Every option in force (the same as run.info, a valid "
          "<code>--config</code> file):</p>\n<pre>"
       << Escape(options_ini) << "</pre>\n</body></html>\n";
  const std::string text = html.str();
  WriteFileAtomically(path, [&](std::ostream& out) { out << text; });
}

}  // namespace sdmvs
