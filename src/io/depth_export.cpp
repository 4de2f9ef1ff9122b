#include "sdmvs/io/depth_export.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <iostream>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <sstream>

#include "sdmvs/core/error.h"
#include "sdmvs/io/dense_map_io.h"
#include "sdmvs/util/atomic_file.h"
#include "util/binary_io.h"

namespace fs = std::filesystem;

namespace sdmvs {
namespace {

template <typename Bytes>
void WriteBytes(const std::string& path, const Bytes& bytes) {
  WriteFileAtomically(path, [&](std::ostream& out) {
    out.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
  });
}

std::vector<uint8_t> EncodePng(const cv::Mat& image) {
  std::vector<uchar> buffer;
  Require(cv::imencode(".png", image, buffer), "PNG encoding failed");
  return buffer;
}

void WritePng(const std::string& path, const cv::Mat& image) {
  std::vector<uchar> buffer;
  Require(cv::imencode(".png", image, buffer), "cannot write '" + path + "': PNG encoding failed");
  WriteBytes(path, buffer);
}

void RequireMap(const std::string& path, const DenseMap& map, int channels) {
  Require(map.width > 0 && map.height > 0 && map.data.size() == static_cast<size_t>(map.width) *
                                                                    map.height * map.channels,
          "cannot write '" + path + "': the map is empty or its size is inconsistent");
  Require(channels == 0 || map.channels == channels,
          "cannot write '" + path + "': expected " + std::to_string(channels) + " channel(s), got " +
              std::to_string(map.channels));
}

bool IsValidDepth(float d) { return std::isfinite(d) && d > 0; }

int ColormapId(const std::string& name) {
  if (name == "turbo") return cv::COLORMAP_TURBO;
  if (name == "jet") return cv::COLORMAP_JET;
  if (name == "viridis") return cv::COLORMAP_VIRIDIS;
  if (name == "inferno") return cv::COLORMAP_INFERNO;
  return -1;  // gray
}

// values in [0, 1] (NaN = invalid) -> BGR image, invalid pixels black.
cv::Mat Colorize(const std::vector<float>& t, int width, int height, const std::string& colormap) {
  cv::Mat gray(height, width, CV_8UC1);
  cv::Mat invalid(height, width, CV_8UC1, cv::Scalar(0));
  for (int y = 0; y < height; ++y) {
    for (int x = 0; x < width; ++x) {
      const float v = t[static_cast<size_t>(y) * width + x];
      if (std::isnan(v)) {
        gray.at<uchar>(y, x) = 0;
        invalid.at<uchar>(y, x) = 255;
      } else {
        gray.at<uchar>(y, x) = static_cast<uchar>(std::lround(std::clamp(v, 0.0f, 1.0f) * 255.0f));
      }
    }
  }
  cv::Mat color;
  const int id = ColormapId(colormap);
  if (id >= 0) {
    cv::applyColorMap(gray, color, id);
  } else {
    cv::cvtColor(gray, color, cv::COLOR_GRAY2BGR);
  }
  color.setTo(cv::Scalar(0, 0, 0), invalid);
  return color;
}

double Percentile(std::vector<float> values, double percent) {
  if (values.empty()) return 0;
  const size_t k = std::min(values.size() - 1,
                            static_cast<size_t>(std::lround(percent / 100.0 * (values.size() - 1))));
  std::nth_element(values.begin(), values.begin() + static_cast<std::ptrdiff_t>(k), values.end());
  return values[k];
}

// Map files "<root>/stereo/<folder>/<name>.<kind>.bin", by name.
std::vector<std::string> FindMapNames(const fs::path& folder, const std::string& kind) {
  std::vector<std::string> names;
  if (!fs::is_directory(folder)) return names;
  const std::string suffix = "." + kind + ".bin";
  for (const auto& entry : fs::recursive_directory_iterator(folder)) {
    if (!entry.is_regular_file()) continue;
    const std::string rel = fs::relative(entry.path(), folder).generic_string();
    if (rel.size() > suffix.size() && rel.compare(rel.size() - suffix.size(), suffix.size(), suffix) == 0) {
      names.push_back(rel.substr(0, rel.size() - suffix.size()));
    }
  }
  std::sort(names.begin(), names.end());
  return names;
}

bool Contains(const std::vector<std::string>& list, const std::string& value) {
  return std::find(list.begin(), list.end(), value) != list.end();
}

}  // namespace

double AutoPng16Scale(double max_depth) {
  double scale = 1e9;
  while (scale > 1e-3 && max_depth * scale > 65535.0) scale /= 10;
  return scale;
}

int WriteDepthPng16(const std::string& path, const DenseMap& depth, double scale) {
  RequireMap(path, depth, 1);
  Require(std::isfinite(scale) && scale > 0,
          "cannot write '" + path + "': the png16 scale must be positive, got " + std::to_string(scale));
  cv::Mat image(depth.height, depth.width, CV_16UC1, cv::Scalar(0));
  int clipped = 0;
  for (int y = 0; y < depth.height; ++y) {
    for (int x = 0; x < depth.width; ++x) {
      const float d = depth.At(x, y);
      if (!IsValidDepth(d)) continue;
      const double value = std::round(d * scale);
      if (value > 65535.0) {
        ++clipped;
        continue;
      }
      image.at<uint16_t>(y, x) = static_cast<uint16_t>(value);
    }
  }
  WritePng(path, image);
  return clipped;
}

void WritePfm(const std::string& path, const DenseMap& map) {
  RequireMap(path, map, 0);
  Require(map.channels == 1 || map.channels == 3,
          "cannot write '" + path + "': PFM holds 1 or 3 channels, got " + std::to_string(map.channels));
  // A negative scale says little-endian.
  std::string bytes = std::string(map.channels == 1 ? "Pf" : "PF") + "\n" + std::to_string(map.width) +
                      " " + std::to_string(map.height) + "\n-1.0\n";
  bytes.reserve(bytes.size() + map.data.size() * 4);
  for (int y = map.height - 1; y >= 0; --y) {  // PFM stores the bottom row first
    for (int x = 0; x < map.width; ++x) {
      for (int c = 0; c < map.channels; ++c) binary::Append<float>(&bytes, map.At(x, y, c));
    }
  }
  WriteBytes(path, bytes);
}

void WriteNpy(const std::string& path, const DenseMap& map) {
  RequireMap(path, map, 0);
  std::string dict = "{'descr': '<f4', 'fortran_order': False, 'shape': (" +
                     std::to_string(map.height) + ", " + std::to_string(map.width) +
                     (map.channels > 1 ? ", " + std::to_string(map.channels) : std::string()) +
                     "), }";
  // Magic (6) + version (2) + header length (2) + dict + padding + '\n' is a multiple of 64.
  const size_t unpadded = 10 + dict.size() + 1;
  dict.append((64 - unpadded % 64) % 64, ' ');
  dict += '\n';
  std::string bytes("\x93NUMPY\x01\x00", 8);
  binary::Append<uint16_t>(&bytes, static_cast<uint16_t>(dict.size()));
  bytes += dict;
  bytes.reserve(bytes.size() + map.data.size() * 4);
  for (int y = 0; y < map.height; ++y) {
    for (int x = 0; x < map.width; ++x) {
      for (int c = 0; c < map.channels; ++c) binary::Append<float>(&bytes, map.At(x, y, c));
    }
  }
  WriteBytes(path, bytes);
}

void PreviewOptions::Check() const {
  Require(colormap == "turbo" || colormap == "jet" || colormap == "viridis" ||
              colormap == "inferno" || colormap == "gray",
          "--preview_colormap must be one of turbo, jet, viridis, inferno, gray; got '" + colormap + "'");
  Require(depth_low_percentile >= 0 && depth_low_percentile < depth_high_percentile &&
              depth_high_percentile <= 100,
          "--preview_depth_percentiles must satisfy 0 <= low < high <= 100, got " +
              std::to_string(depth_low_percentile) + ", " + std::to_string(depth_high_percentile));
  Require(std::isfinite(cost_min) && std::isfinite(cost_max) && cost_min < cost_max,
          "--preview_cost_range must satisfy min < max, got " + std::to_string(cost_min) + ", " +
              std::to_string(cost_max));
}

void PreviewOptions::Print() const {
  std::cout << "PreviewOptions:\n"
            << "  colormap = " << colormap << "\n"
            << "  depth_low_percentile = " << depth_low_percentile << "\n"
            << "  depth_high_percentile = " << depth_high_percentile << "\n"
            << "  cost_min = " << cost_min << "\n"
            << "  cost_max = " << cost_max << "\n";
}

std::vector<uint8_t> EncodeDepthPreview(const DenseMap& depth, const PreviewOptions& options) {
  options.Check();
  RequireMap("a depth preview", depth, 1);
  std::vector<float> valid;
  for (float d : depth.data) {
    if (IsValidDepth(d)) valid.push_back(d);
  }
  const double low = Percentile(valid, options.depth_low_percentile);
  const double high = Percentile(valid, options.depth_high_percentile);
  const double range = high > low ? high - low : 1.0;
  std::vector<float> t(depth.data.size(), NAN);
  for (size_t i = 0; i < depth.data.size(); ++i) {
    if (IsValidDepth(depth.data[i])) t[i] = static_cast<float>((depth.data[i] - low) / range);
  }
  return EncodePng(Colorize(t, depth.width, depth.height, options.colormap));
}

std::vector<uint8_t> EncodeNormalPreview(const DenseMap& normal) {
  RequireMap("a normal preview", normal, 3);
  cv::Mat image(normal.height, normal.width, CV_8UC3, cv::Scalar(0, 0, 0));
  for (int y = 0; y < normal.height; ++y) {
    for (int x = 0; x < normal.width; ++x) {
      const float n[3] = {normal.At(x, y, 0), normal.At(x, y, 1), normal.At(x, y, 2)};
      if (!std::isfinite(n[0]) || !std::isfinite(n[1]) || !std::isfinite(n[2]) ||
          n[0] * n[0] + n[1] * n[1] + n[2] * n[2] < 0.25f) {
        continue;  // no normal: black
      }
      cv::Vec3b& bgr = image.at<cv::Vec3b>(y, x);
      for (int c = 0; c < 3; ++c) {
        // RGB = (n * 0.5 + 0.5) * 255; OpenCV stores BGR.
        bgr[2 - c] = static_cast<uchar>(std::lround(std::clamp(n[c] * 0.5f + 0.5f, 0.0f, 1.0f) * 255.0f));
      }
    }
  }
  return EncodePng(image);
}

void WriteDepthPreview(const std::string& path, const DenseMap& depth, const PreviewOptions& options) {
  RequireMap(path, depth, 1);
  WriteBytes(path, EncodeDepthPreview(depth, options));
}

void WriteNormalPreview(const std::string& path, const DenseMap& normal) {
  RequireMap(path, normal, 3);
  WriteBytes(path, EncodeNormalPreview(normal));
}

void WriteCostPreview(const std::string& path, const DenseMap& cost, const PreviewOptions& options) {
  options.Check();
  RequireMap(path, cost, 1);
  std::vector<float> t(cost.data.size(), NAN);
  for (size_t i = 0; i < cost.data.size(); ++i) {
    if (std::isfinite(cost.data[i])) {
      t[i] = static_cast<float>((cost.data[i] - options.cost_min) / (options.cost_max - options.cost_min));
    }
  }
  WritePng(path, Colorize(t, cost.width, cost.height, options.colormap));
}

void WriteViewPreviews(const std::string& stereo_root, const std::string& name,
                       const DenseMap& depth, const DenseMap& normal, const DenseMap& cost,
                       const PreviewOptions& options) {
  const std::string base = stereo_root + "/previews/" + name;
  if (!depth.Empty()) WriteDepthPreview(base + ".depth.png", depth, options);
  if (!normal.Empty()) WriteNormalPreview(base + ".normal.png", normal);
  if (!cost.Empty()) WriteCostPreview(base + ".cost.png", cost, options);
}

void ExportDepthOptions::Check() const {
  Require(!formats.empty(), "--formats must name at least one of png16, pfm, npy, preview");
  for (const std::string& f : formats) {
    Require(f == "png16" || f == "pfm" || f == "npy" || f == "preview",
            "--formats: '" + f + "' is not one of png16, pfm, npy, preview");
  }
  Require(!maps.empty(), "--maps must name at least one of depth, normal, cost");
  for (const std::string& m : maps) {
    Require(m == "depth" || m == "normal" || m == "cost",
            "--maps: '" + m + "' is not one of depth, normal, cost");
  }
  Require(kind == "geometric" || kind == "photometric",
          "--kind must be geometric or photometric, got '" + kind + "'");
  Require(std::isfinite(png16_scale) && png16_scale >= 0,
          "--png16_scale must be >= 0 (0 = automatic), got " + std::to_string(png16_scale));
  preview.Check();
}

void ExportDepthOptions::Print() const {
  std::cout << "ExportDepthOptions:\n  formats =";
  for (size_t i = 0; i < formats.size(); ++i) std::cout << (i ? "," : " ") << formats[i];
  std::cout << "\n  maps =";
  for (size_t i = 0; i < maps.size(); ++i) std::cout << (i ? "," : " ") << maps[i];
  std::cout << "\n  kind = " << kind << "\n"
            << "  output_path = " << output_path << "\n"
            << "  png16_scale = " << png16_scale << "\n";
  preview.Print();
}

ExportDepthReport RunExportDepth(const std::string& workspace, const ExportDepthOptions& options,
                                 const std::string& output_root) {
  options.Check();
  const fs::path root = output_root.empty() ? fs::path(workspace) : fs::path(output_root);
  const fs::path stereo = root / "stereo";
  const std::vector<std::string> names = FindMapNames(stereo / "depth_maps", options.kind);
  Require(!names.empty(), "export-depth: no " + options.kind + " depth maps in '" +
                              (stereo / "depth_maps").string() + "'");
  ExportDepthReport report;
  report.output_path = options.output_path.empty() ? (stereo / "export").string() : options.output_path;
  const bool png16 = Contains(options.formats, "png16") && Contains(options.maps, "depth");

  report.png16_scale = options.png16_scale;
  if (png16 && report.png16_scale == 0) {
    double max_depth = 0;
    for (const std::string& name : names) {
      const DenseMap depth = ReadDenseMap((stereo / "depth_maps" / (name + "." + options.kind + ".bin")).string());
      for (float d : depth.data) {
        if (IsValidDepth(d)) max_depth = std::max(max_depth, static_cast<double>(d));
      }
    }
    report.png16_scale = AutoPng16Scale(max_depth);
  }

  const char* folders[] = {"depth_maps", "normal_maps", "cost_maps"};
  const char* map_names[] = {"depth", "normal", "cost"};
  for (const std::string& name : names) {
    for (int m = 0; m < 3; ++m) {
      if (!Contains(options.maps, map_names[m])) continue;
      const fs::path source = stereo / folders[m] / (name + "." + options.kind + ".bin");
      if (!fs::is_regular_file(source)) {
        std::cout << "no " << map_names[m] << " map for " << name << ", skipped\n";
        continue;
      }
      const DenseMap map = ReadDenseMap(source.string());
      const std::string base = report.output_path + "/" + name + "." + map_names[m];
      if (m == 0 && png16) {
        report.clipped_pixels += WriteDepthPng16(base + ".png", map, report.png16_scale);
        ++report.files;
      }
      if (Contains(options.formats, "pfm")) {
        WritePfm(base + ".pfm", map);
        ++report.files;
      }
      if (Contains(options.formats, "npy")) {
        WriteNpy(base + ".npy", map);
        ++report.files;
      }
      if (Contains(options.formats, "preview")) {
        if (m == 0) WriteDepthPreview(base + ".preview.png", map, options.preview);
        if (m == 1) WriteNormalPreview(base + ".preview.png", map);
        if (m == 2) WriteCostPreview(base + ".preview.png", map, options.preview);
        ++report.files;
      }
    }
    ++report.views;
  }
  if (png16) {
    std::ostringstream text;
    text << "# png16 depth: depth (scene units) = value / scale; value 0 = no depth\nscale "
         << report.png16_scale << "\n";
    const std::string content = text.str();
    WriteFileAtomically(report.output_path + "/png16_scale.txt",
                        [&](std::ostream& out) { out << content; });
  }
  std::cout << "Exported " << report.files << " files for " << report.views << " views to "
            << report.output_path;
  if (png16) std::cout << " (png16 scale " << report.png16_scale << " per scene unit)";
  std::cout << "\n";
  if (report.clipped_pixels > 0) {
    std::cout << "warning: " << report.clipped_pixels
              << " depths exceeded 65535 / scale and were written as 0; lower --png16_scale\n";
  }
  return report;
}

}  // namespace sdmvs
