// Instance masks: SegmentationOptions, mask loading (label or colour PNGs), the built-in
// OpenCV segmentations, per-view mask lookup and nearest-neighbour resampling.
#include "sdmvs/seg/instance_masks.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <iterator>
#include <limits>
#include <queue>
#include <tuple>
#include <sstream>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/ximgproc.hpp>

#include "sdmvs/core/error.h"
#include "sdmvs/seg/boundary_distances.h"
#include "sdmvs/core/image.h"

namespace sdmvs {
namespace fs = std::filesystem;
namespace {

const std::vector<std::string> kMethods = {"auto", "sam", "graph", "slic", "none"};
constexpr size_t kMaxLabels = 65535;  // labels 1..65535 of a uint16 map

template <typename T>
std::string Text(T value) {
  std::ostringstream out;
  out << value;
  return out.str();
}

std::string SizeText(int width, int height) {
  return std::to_string(width) + "x" + std::to_string(height);
}

void CheckField(bool ok, const char* field, const std::string& value, const std::string& rule) {
  Require(ok, std::string("--Segmentation.") + field + " " + value + ": must be " + rule);
}

// Maps the distinct values of `values` to 1..n in increasing order (keep_zero: 0 stays 0 and
// the others become 1..n). Throws when n exceeds the uint16 label range; `what` names the
// source in that error.
template <typename T>
std::vector<uint16_t> CompactLabels(const std::vector<T>& values, bool keep_zero,
                                    const std::string& what) {
  std::vector<T> distinct = values;
  std::sort(distinct.begin(), distinct.end());
  distinct.erase(std::unique(distinct.begin(), distinct.end()), distinct.end());
  const bool has_zero = keep_zero && !distinct.empty() && distinct.front() == T(0);
  const size_t first = has_zero ? 1 : 0;
  Require(distinct.size() - first <= kMaxLabels,
          what + " has " + std::to_string(distinct.size() - first) + " distinct instances, more than " +
              std::to_string(kMaxLabels));
  std::vector<uint16_t> labels(values.size());
  for (size_t i = 0; i < values.size(); ++i) {
    if (has_zero && values[i] == T(0)) {
      labels[i] = 0;
      continue;
    }
    const size_t index = std::lower_bound(distinct.begin(), distinct.end(), values[i]) - distinct.begin();
    labels[i] = static_cast<uint16_t>(index - first + 1);
  }
  return labels;
}

std::vector<uchar> ReadBytes(const std::string& path) {
  std::error_code ec;
  Require(fs::exists(path, ec), "cannot read mask '" + path + "': no such file");
  Require(fs::is_regular_file(path, ec), "cannot read mask '" + path + "': not a regular file");
  std::ifstream in(path, std::ios::binary);
  Require(static_cast<bool>(in), "cannot read mask '" + path + "': cannot open the file");
  std::vector<uchar> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  Require(!in.bad(), "cannot read mask '" + path + "': read error");
  return bytes;
}

// Packs the colour of every pixel of a 3- or 4-channel 8/16-bit image into one integer
// (R, G, B from high to low bits; alpha ignored). OpenCV stores B, G, R.
template <typename Channel>
std::vector<uint64_t> PackColours(const cv::Mat& image) {
  const int channels = image.channels();
  const int bits = 8 * static_cast<int>(sizeof(Channel));
  std::vector<uint64_t> packed(static_cast<size_t>(image.rows) * image.cols);
  for (int y = 0; y < image.rows; ++y) {
    const Channel* row = image.ptr<Channel>(y);
    for (int x = 0; x < image.cols; ++x) {
      const Channel* px = row + static_cast<size_t>(x) * channels;
      packed[static_cast<size_t>(y) * image.cols + x] =
          (static_cast<uint64_t>(px[2]) << (2 * bits)) | (static_cast<uint64_t>(px[1]) << bits) | px[0];
    }
  }
  return packed;
}

// The image as an 8-bit cv::Mat (RGB when it has colour, else gray), optionally stretched.
cv::Mat ToSegmentationInput(const Image& image, bool contrast_stretch) {
  const size_t n = static_cast<size_t>(image.width) * image.height;
  Require(image.width > 0 && image.height > 0, "cannot segment an empty image");
  const bool colour = image.rgb.size() == 3 * n;
  Require(colour || image.gray.size() == n,
          "cannot segment a " + SizeText(image.width, image.height) + " image without pixels");
  cv::Mat mat;
  if (colour) {
    mat = cv::Mat(image.height, image.width, CV_8UC3, const_cast<uint8_t*>(image.rgb.data())).clone();
  } else {
    cv::Mat(image.height, image.width, CV_32F, const_cast<float*>(image.gray.data()))
        .convertTo(mat, CV_8U);
  }
  if (!contrast_stretch) return mat;
  // Percentiles of the luminance, so every channel gets the same linear map (hues stay).
  std::vector<float> gray;
  if (image.gray.size() == n) {
    gray = image.gray;
  } else {
    cv::Mat g;
    cv::cvtColor(mat, g, cv::COLOR_RGB2GRAY);
    gray.assign(g.begin<uchar>(), g.end<uchar>());
  }
  const size_t lo_index = n / 100, hi_index = std::min(n - 1, n * 99 / 100);
  std::nth_element(gray.begin(), gray.begin() + lo_index, gray.end());
  const float lo = gray[lo_index];
  std::nth_element(gray.begin(), gray.begin() + hi_index, gray.end());
  const float hi = gray[hi_index];
  if (hi - lo >= 1.0f) {
    const double scale = 255.0 / (hi - lo);
    mat.convertTo(mat, CV_8U, scale, -lo * scale);  // saturates outside [lo, hi]
  }
  return mat;
}

LabelMap FromSegments(const cv::Mat& segments, const std::string& option_to_raise) {
  LabelMap map;
  map.width = segments.cols;
  map.height = segments.rows;
  std::vector<int32_t> values(static_cast<size_t>(map.width) * map.height);
  for (int y = 0; y < map.height; ++y) {
    const int32_t* row = segments.ptr<int32_t>(y);
    std::copy(row, row + map.width, values.begin() + static_cast<size_t>(y) * map.width);
  }
  try {
    map.labels = CompactLabels(values, /*keep_zero=*/false, "the segmentation");
  } catch (const Error& e) {
    throw Error(std::string(e.what()) + "; raise " + option_to_raise);
  }
  return map;
}

// Dissolves "strips": segments most of whose pixels lie on a run narrower than max_width in x or
// y. The graph segmentation's pre-blur turns a crisp straight edge into a ramp of uniform
// 1-2 pixel lines that stay segments of their own (seen along the floor/wall edge of
// sdmvs-synth's textureless scene; none on the real test images). Their pixels go to the
// adjacent non-strip segments by seeded region growing: always the (pixel, segment) pair of
// smallest colour distance to the segment's mean first, so each side of the edge takes back
// its own colour. Ties go to the lower pixel index, then label: deterministic. Nothing changes
// when every segment is a strip (images a few pixels across).
void DissolveThinSegments(LabelMap* map, const cv::Mat& colours, int max_width) {
  if (max_width <= 0) return;
  const int w = map->width, h = map->height;
  const size_t n = map->labels.size();
  std::vector<uint8_t> distances(4 * n);
  BoundaryDistances(map->labels.data(), w, h, distances.data());
  std::vector<int> area(kMaxLabels + 1, 0), thin(kMaxLabels + 1, 0);
  for (size_t i = 0; i < n; ++i) {
    const int run_x = distances[4 * i] + distances[4 * i + 1] + 1;
    const int run_y = distances[4 * i + 2] + distances[4 * i + 3] + 1;
    ++area[map->labels[i]];
    if (std::min(run_x, run_y) <= max_width) ++thin[map->labels[i]];
  }
  std::vector<uint8_t> unassigned(n, 0);
  size_t remaining = 0;
  for (size_t i = 0; i < n; ++i) {
    if (2 * thin[map->labels[i]] > area[map->labels[i]]) {
      unassigned[i] = 1;
      ++remaining;
    }
  }
  if (remaining == 0 || remaining == n) return;

  const int channels = colours.channels();
  const uint8_t* pixels = colours.ptr<uint8_t>(0);  // continuous: made by clone / convertTo
  std::vector<double> mean(static_cast<size_t>(kMaxLabels + 1) * channels, 0.0);
  std::vector<int> count(kMaxLabels + 1, 0);
  for (size_t i = 0; i < n; ++i) {
    if (unassigned[i]) continue;
    ++count[map->labels[i]];
    for (int c = 0; c < channels; ++c) mean[map->labels[i] * channels + c] += pixels[i * channels + c];
  }
  for (size_t l = 0; l <= kMaxLabels; ++l) {
    for (int c = 0; c < channels && count[l] > 0; ++c) mean[l * channels + c] /= count[l];
  }
  auto distance_to = [&](size_t i, uint16_t label) {
    double d = 0;
    for (int c = 0; c < channels; ++c) d += std::fabs(pixels[i * channels + c] - mean[label * channels + c]);
    return d;
  };
  using Entry = std::tuple<double, size_t, uint16_t>;  // colour distance, pixel, label
  std::priority_queue<Entry, std::vector<Entry>, std::greater<Entry>> queue;
  auto push_neighbours = [&](size_t i, uint16_t label) {
    const int x = static_cast<int>(i % w), y = static_cast<int>(i / w);
    if (x > 0 && unassigned[i - 1]) queue.emplace(distance_to(i - 1, label), i - 1, label);
    if (x + 1 < w && unassigned[i + 1]) queue.emplace(distance_to(i + 1, label), i + 1, label);
    if (y > 0 && unassigned[i - w]) queue.emplace(distance_to(i - w, label), i - w, label);
    if (y + 1 < h && unassigned[i + w]) queue.emplace(distance_to(i + w, label), i + w, label);
  };
  for (size_t i = 0; i < n; ++i) {
    if (!unassigned[i]) push_neighbours(i, map->labels[i]);
  }
  while (!queue.empty()) {
    const auto [d, i, label] = queue.top();
    queue.pop();
    if (!unassigned[i]) continue;
    unassigned[i] = 0;
    map->labels[i] = label;
    push_neighbours(i, label);
  }
}

LabelMap SingleLabel(int width, int height) {
  LabelMap map;
  map.width = width;
  map.height = height;
  map.labels.assign(static_cast<size_t>(width) * height, 1);
  return map;
}

// A mask and an image of the same aspect ratio up to the rounding of a resize (under one pixel
// per side, either way round).
bool SameAspect(int mask_w, int mask_h, int image_w, int image_h) {
  const double cross = static_cast<double>(mask_w) * image_h - static_cast<double>(mask_h) * image_w;
  return std::fabs(cross) <= std::max(mask_w + mask_h, image_w + image_h);
}

LabelMap RunSegmentation(const Image& image, const SegmentationOptions& options) {
  cv::Mat input = ToSegmentationInput(image, options.contrast_stretch);
  cv::Mat segments;
  if (options.method == "graph") {
    const double pixels = static_cast<double>(image.width) * image.height;
    const int min_size = std::max(1, static_cast<int>(std::lround(options.graph_min_size * pixels)));
    cv::Ptr<cv::ximgproc::segmentation::GraphSegmentation> graph =
        cv::ximgproc::segmentation::createGraphSegmentation(
            options.graph_sigma, static_cast<float>(options.graph_k), min_size);
    graph->processImage(input, segments);
    LabelMap map = FromSegments(segments, "--Segmentation.graph_k or --Segmentation.graph_min_size");
    DissolveThinSegments(&map, input, options.thin_segment_width);
    map.labels = CompactLabels(map.labels, /*keep_zero=*/false, "the segmentation");
    return map;
  }
  // SLIC's distance mixes colour and position; CIELab makes the colour part perceptual.
  cv::Mat lab;  // a buffer of its own: input keeps the colours for DissolveThinSegments
  if (input.channels() == 3) {
    cv::cvtColor(input, lab, cv::COLOR_RGB2Lab);
  } else {
    lab = input;
  }
  const int region = std::min({options.slic_region_size, image.width, image.height});
  cv::Ptr<cv::ximgproc::SuperpixelSLIC> slic = cv::ximgproc::createSuperpixelSLIC(
      lab, cv::ximgproc::SLIC, std::max(1, region), static_cast<float>(options.slic_ruler));
  slic->iterate(options.slic_iterations);
  slic->enforceLabelConnectivity();
  slic->getLabels(segments);
  LabelMap map = FromSegments(segments, "--Segmentation.slic_region_size");
  DissolveThinSegments(&map, input, options.thin_segment_width);
  map.labels = CompactLabels(map.labels, /*keep_zero=*/false, "the segmentation");
  return map;
}

}  // namespace

void SegmentationOptions::Check() const {
  Require(std::find(kMethods.begin(), kMethods.end(), method) != kMethods.end(),
          "--segmentation '" + method + "': allowed values are auto, sam, graph, slic, none");
  // OpenCV derives the blur kernel from sigma and asserts on sigma 0.
  CheckField(std::isfinite(graph_sigma) && graph_sigma > 0 && graph_sigma <= 100, "graph_sigma",
             Text(graph_sigma), "a positive number of pixels (at most 100)");
  CheckField(std::isfinite(graph_k) && graph_k > 0, "graph_k", Text(graph_k), "positive");
  CheckField(std::isfinite(graph_min_size) && graph_min_size >= 0 && graph_min_size < 1,
             "graph_min_size", Text(graph_min_size), "a share of the pixels in [0, 1)");
  CheckField(thin_segment_width >= 0 && thin_segment_width <= 16, "thin_segment_width",
             Text(thin_segment_width), "in 0..16 pixels (0 = keep thin segments)");
  CheckField(slic_region_size >= 2 && slic_region_size <= 4096, "slic_region_size",
             Text(slic_region_size), "in 2..4096 pixels");
  CheckField(std::isfinite(slic_ruler) && slic_ruler > 0, "slic_ruler", Text(slic_ruler), "positive");
  CheckField(slic_iterations >= 1 && slic_iterations <= 100, "slic_iterations",
             Text(slic_iterations), "in 1..100");
}

void SegmentationOptions::Print() const {
  std::cout << "[Segmentation]\n"
            << "  method = " << method << "\n"
            << "  contrast_stretch = " << (contrast_stretch ? "true" : "false") << "\n"
            << "  thin_segment_width = " << thin_segment_width << "\n"
            << "  graph_sigma = " << graph_sigma << "\n"
            << "  graph_k = " << graph_k << "\n"
            << "  graph_min_size = " << graph_min_size << "\n"
            << "  slic_region_size = " << slic_region_size << "\n"
            << "  slic_ruler = " << slic_ruler << "\n"
            << "  slic_iterations = " << slic_iterations << "\n";
}

int CountLabels(const LabelMap& map) {
  std::vector<bool> seen(65536, false);
  int count = 0;
  for (uint16_t label : map.labels) {
    if (!seen[label]) {
      seen[label] = true;
      ++count;
    }
  }
  return count;
}

LabelMap LoadInstanceMask(const std::string& path, int expected_width, int expected_height,
                          const std::string& image_name) {
  const std::vector<uchar> bytes = ReadBytes(path);
  cv::Mat image;
  try {
    image = cv::imdecode(bytes, cv::IMREAD_UNCHANGED);
  } catch (const cv::Exception& e) {
    throw Error("cannot read mask '" + path + "': " + e.err);
  }
  Require(!image.empty(), "cannot read mask '" + path + "': not an image OpenCV can decode");
  const int depth = image.depth();
  Require(depth == CV_8U || depth == CV_16U,
          "mask '" + path + "': pixels are not 8- or 16-bit integers; expected a label image");
  const int channels = image.channels();
  Require(channels >= 1 && channels <= 4,
          "mask '" + path + "': " + std::to_string(channels) + " channels; expected 1, 3 or 4");
  if (expected_width > 0 && expected_height > 0 &&
      (image.cols != expected_width || image.rows != expected_height)) {
    throw Error("mask '" + path + "' is " + SizeText(image.cols, image.rows) + " but " +
                (image_name.empty() ? std::string("its image") : "image '" + image_name + "'") +
                " is " + SizeText(expected_width, expected_height));
  }

  LabelMap map;
  map.width = image.cols;
  map.height = image.rows;
  map.labels.resize(static_cast<size_t>(map.width) * map.height);
  if (channels <= 2) {  // label image (a second channel is alpha)
    for (int y = 0; y < map.height; ++y) {
      for (int x = 0; x < map.width; ++x) {
        const size_t i = static_cast<size_t>(y) * map.width + x;
        map.labels[i] = depth == CV_8U ? image.ptr<uint8_t>(y)[x * channels]
                                       : image.ptr<uint16_t>(y)[x * channels];
      }
    }
  } else {  // colour-coded instances
    const std::vector<uint64_t> packed =
        depth == CV_8U ? PackColours<uint8_t>(image) : PackColours<uint16_t>(image);
    map.labels = CompactLabels(packed, /*keep_zero=*/true, "mask '" + path + "'");
  }
  return map;
}

LabelMap SegmentImage(const Image& image, const SegmentationOptions& options) {
  options.Check();
  if (options.method == "none") return SingleLabel(image.width, image.height);
  Require(options.method == "graph" || options.method == "slic",
          "--segmentation " + options.method +
              ": SegmentImage runs only the built-in methods graph, slic and none");
  try {
    return RunSegmentation(image, options);
  } catch (const cv::Exception& e) {
    throw Error("--segmentation " + options.method + " failed on a " +
                SizeText(image.width, image.height) + " image: " + e.err);
  }
}

std::vector<std::string> InstanceMaskCandidates(const std::string& workspace_root,
                                                const std::string& view_name) {
  const fs::path masks = fs::path(workspace_root) / "masks";
  std::vector<std::string> candidates = {(masks / (view_name + ".png")).string()};
  fs::path stem = fs::path(view_name);
  stem.replace_extension(".png");
  const std::string second = (masks / stem).string();
  if (second != candidates.front()) candidates.push_back(second);
  return candidates;
}

std::string FindInstanceMask(const std::string& workspace_root, const std::string& view_name) {
  for (const std::string& path : InstanceMaskCandidates(workspace_root, view_name)) {
    std::error_code ec;
    if (fs::is_regular_file(path, ec)) return path;
  }
  return "";
}

std::string ResolveSegmentationMethod(const std::string& workspace_root,
                                      const std::vector<View>& views,
                                      const SegmentationOptions& options) {
  options.Check();
  if (options.method != "auto") return options.method;
  if (views.empty()) return "graph";
  for (const View& view : views) {
    if (FindInstanceMask(workspace_root, view.name).empty()) return "graph";
  }
  return "sam";
}

void CheckInstanceMask(const std::string& workspace_root, const View& view, bool required) {
  const std::string path = FindInstanceMask(workspace_root, view.name);
  if (path.empty()) {
    if (!required) return;
    const std::vector<std::string> candidates = InstanceMaskCandidates(workspace_root, view.name);
    std::string message = "--segmentation sam: no mask for image '" + view.name + "': expected '" +
                          candidates.front() + "'";
    if (candidates.size() > 1) message += " (or '" + candidates[1] + "')";
    throw Error(message);
  }
  int width = 0, height = 0;
  try {
    ReadImageSize(path, &width, &height);
  } catch (const Error& e) {
    const std::string what = e.what();
    const size_t colon = what.find("': ");
    throw Error("cannot read mask '" + path + "': " +
                (colon == std::string::npos ? what : what.substr(colon + 3)));
  }
  const int image_w = view.camera.width, image_h = view.camera.height;
  if (width == image_w && height == image_h) return;
  Require(SameAspect(width, height, image_w, image_h),
          "mask '" + path + "' is " + SizeText(width, height) + " but image '" + view.name +
              "' is " + SizeText(image_w, image_h) +
              ": a mask needs the image's size or at least its aspect ratio");
}

LabelMap InstanceMaskForView(const std::string& workspace_root, const View& view,
                             const Image& image_at_working_resolution,
                             const SegmentationOptions& options) {
  options.Check();
  const Image& image = image_at_working_resolution;
  if (options.method != "auto" && options.method != "sam") return SegmentImage(image, options);

  const std::string path = FindInstanceMask(workspace_root, view.name);
  if (path.empty()) {
    if (options.method == "sam") {
      const std::vector<std::string> candidates = InstanceMaskCandidates(workspace_root, view.name);
      std::string message = "--segmentation sam: no mask for image '" + view.name + "': expected '" +
                            candidates.front() + "'";
      if (candidates.size() > 1) message += " (or '" + candidates[1] + "')";
      throw Error(message);
    }
    SegmentationOptions fallback = options;
    fallback.method = "graph";
    return SegmentImage(image, fallback);
  }
  LabelMap mask = LoadInstanceMask(path, 0, 0);
  if (mask.width == image.width && mask.height == image.height) return mask;
  Require(SameAspect(mask.width, mask.height, image.width, image.height),
          "mask '" + path + "' is " + SizeText(mask.width, mask.height) + " but image '" + view.name +
              "' is " + SizeText(image.width, image.height) +
              ": a mask needs the image's size or at least its aspect ratio");
  return ResampleLabels(mask, image.width, image.height);
}

LabelMap ResampleLabels(const LabelMap& map, int new_width, int new_height) {
  Require(new_width > 0 && new_height > 0,
          "cannot resample a label map to " + SizeText(new_width, new_height));
  Require(map.width > 0 && map.height > 0 &&
              map.labels.size() == static_cast<size_t>(map.width) * map.height,
          "cannot resample a " + SizeText(map.width, map.height) + " label map with " +
              std::to_string(map.labels.size()) + " labels");
  LabelMap out;
  out.width = new_width;
  out.height = new_height;
  out.labels.resize(static_cast<size_t>(new_width) * new_height);
  // floor((x + 0.5) * W / w) = floor((2x + 1) * W / 2w) in exact integer arithmetic.
  std::vector<int> source_x(new_width);
  for (int x = 0; x < new_width; ++x) {
    source_x[x] = static_cast<int>((2 * static_cast<int64_t>(x) + 1) * map.width / (2 * static_cast<int64_t>(new_width)));
  }
  for (int y = 0; y < new_height; ++y) {
    const int sy = static_cast<int>((2 * static_cast<int64_t>(y) + 1) * map.height /
                                    (2 * static_cast<int64_t>(new_height)));
    const uint16_t* src = map.labels.data() + static_cast<size_t>(sy) * map.width;
    uint16_t* dst = out.labels.data() + static_cast<size_t>(y) * new_width;
    for (int x = 0; x < new_width; ++x) dst[x] = src[source_x[x]];
  }
  return out;
}

LabelMap DownsampleLabels(const LabelMap& map, int new_width, int new_height) {
  Require(new_width <= map.width && new_height <= map.height,
          "DownsampleLabels: " + SizeText(new_width, new_height) + " is larger than the " +
              SizeText(map.width, map.height) + " label map");
  return ResampleLabels(map, new_width, new_height);
}

std::vector<LabelMap> LabelPyramid(const LabelMap& level0, int num_levels) {
  Require(num_levels >= 1, "LabelPyramid: num_levels must be >= 1, got " + std::to_string(num_levels));
  std::vector<LabelMap> levels = {level0};
  for (int l = 1; l < num_levels; ++l) {
    levels.push_back(DownsampleLabels(level0, std::max(1, level0.width >> l),
                                      std::max(1, level0.height >> l)));
  }
  return levels;
}

}  // namespace sdmvs
