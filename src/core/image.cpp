#include "sdmvs/core/image.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "sdmvs/core/error.h"

namespace sdmvs {
namespace {

[[noreturn]] void CannotRead(const std::string& path, const std::string& why) {
  throw Error("cannot read image '" + path + "': " + why);
}

std::string WhyUnreadable(const std::string& path) {
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) return "no such file";
  if (std::filesystem::is_directory(path, ec)) return "it is a folder";
  if (!std::filesystem::is_regular_file(path, ec)) return "not a regular file";
  if (!std::ifstream(path, std::ios::binary)) return "cannot open it (permissions?)";
  if (std::filesystem::file_size(path, ec) == 0 && !ec) return "the file is empty";
  return "not an image format OpenCV can decode, or the file is corrupt";
}

bool Openable(const std::string& path) {
  std::error_code ec;
  return std::filesystem::is_regular_file(path, ec) && static_cast<bool>(std::ifstream(path, std::ios::binary));
}

uint32_t BigEndian32(const unsigned char* p) {
  return (uint32_t(p[0]) << 24) | (uint32_t(p[1]) << 16) | (uint32_t(p[2]) << 8) | uint32_t(p[3]);
}
uint32_t BigEndian16(const unsigned char* p) { return (uint32_t(p[0]) << 8) | uint32_t(p[1]); }

// PNG: the IHDR chunk must come first and holds width and height (big endian).
bool PngSize(std::ifstream& in, int* width, int* height) {
  std::array<unsigned char, 24> head{};
  in.seekg(0);
  if (!in.read(reinterpret_cast<char*>(head.data()), head.size())) return false;
  static const unsigned char kSignature[8] = {0x89, 'P', 'N', 'G', 0x0D, 0x0A, 0x1A, 0x0A};
  if (!std::equal(kSignature, kSignature + 8, head.begin())) return false;
  if (head[12] != 'I' || head[13] != 'H' || head[14] != 'D' || head[15] != 'R') return false;
  const uint32_t w = BigEndian32(&head[16]), h = BigEndian32(&head[20]);
  if (w == 0 || h == 0 || w > (1u << 30) || h > (1u << 30)) return false;
  *width = static_cast<int>(w);
  *height = static_cast<int>(h);
  return true;
}

// JPEG: walk the marker segments up to the first start-of-frame marker.
bool JpegSize(std::ifstream& in, int* width, int* height) {
  in.seekg(0);
  unsigned char soi[2];
  if (!in.read(reinterpret_cast<char*>(soi), 2) || soi[0] != 0xFF || soi[1] != 0xD8) return false;
  for (int segments = 0; segments < 10000; ++segments) {
    int c = in.get();
    if (c != 0xFF) return false;
    while (c == 0xFF) c = in.get();  // fill bytes
    if (c == EOF) return false;
    const int marker = c;
    if (marker == 0x01 || (marker >= 0xD0 && marker <= 0xD8)) continue;  // no length field
    if (marker == 0xD9 || marker == 0xDA) return false;  // end of image / scan before a frame
    unsigned char len_bytes[2];
    if (!in.read(reinterpret_cast<char*>(len_bytes), 2)) return false;
    const uint32_t length = BigEndian16(len_bytes);
    if (length < 2) return false;
    const bool start_of_frame = marker >= 0xC0 && marker <= 0xCF && marker != 0xC4 &&
                                marker != 0xC8 && marker != 0xCC;
    if (start_of_frame) {
      unsigned char frame[5];
      if (length < 7 || !in.read(reinterpret_cast<char*>(frame), 5)) return false;
      const uint32_t h = BigEndian16(&frame[1]), w = BigEndian16(&frame[3]);
      if (w == 0 || h == 0) return false;  // height 0 = defined later (DNL); decode instead
      *width = static_cast<int>(w);
      *height = static_cast<int>(h);
      return true;
    }
    in.seekg(length - 2, std::ios::cur);
    if (!in) return false;
  }
  return false;
}

// The last bytes of a file (at most `count`), and the file's size.
std::string Tail(std::ifstream& in, size_t count, uint64_t* size) {
  in.clear();
  in.seekg(0, std::ios::end);
  const std::streamoff end = in.tellg();
  *size = end > 0 ? static_cast<uint64_t>(end) : 0;
  const size_t n = static_cast<size_t>(std::min<uint64_t>(*size, count));
  std::string tail(n, '\0');
  in.seekg(static_cast<std::streamoff>(*size - n));
  in.read(&tail[0], static_cast<std::streamsize>(n));
  tail.resize(static_cast<size_t>(std::max<std::streamsize>(in.gcount(), 0)));
  return tail;
}

constexpr size_t kTailBytes = 4096;  // trailing bytes searched for the end marker

// "" when a PNG or JPEG file ends the way a complete one does, else why not. A cut-off file
// otherwise decodes "successfully" with its lower part grey (JPEG) or fails only after the
// depth stage has started; the end marker tells up front. Other formats: "".
std::string TruncationProblem(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return "";
  unsigned char magic[8] = {0};
  in.read(reinterpret_cast<char*>(magic), 8);
  if (in.gcount() < 2) return "";
  uint64_t size = 0;
  static const unsigned char kPng[8] = {0x89, 'P', 'N', 'G', 0x0D, 0x0A, 0x1A, 0x0A};
  if (in.gcount() == 8 && std::equal(kPng, kPng + 8, magic)) {
    // The IEND chunk comes last: its type is 8 bytes before the end (4 more hold its CRC).
    const std::string tail = Tail(in, kTailBytes, &size);
    if (tail.find("IEND") == std::string::npos) {
      return "the PNG file is truncated (" + std::to_string(size) + " bytes, no IEND chunk at its end)";
    }
    return "";
  }
  if (magic[0] == 0xFF && magic[1] == 0xD8) {
    // Entropy-coded data never holds FF D9, so a complete file has its end-of-image marker
    // near the end (an EXIF thumbnail's own marker sits near the start).
    const std::string tail = Tail(in, kTailBytes, &size);
    const bool whole_file = tail.size() == size;
    const size_t eoi = tail.rfind("\xFF\xD9");
    const size_t sos = whole_file ? tail.find("\xFF\xDA") : 0;
    if (eoi == std::string::npos || (whole_file && (sos == std::string::npos || eoi < sos))) {
      return "the JPEG file is truncated (" + std::to_string(size) +
             " bytes, no end-of-image marker after its image data)";
    }
  }
  return "";
}

}  // namespace

void ReadImageSize(const std::string& path, int* width, int* height) {
  {
    std::ifstream in(path, std::ios::binary);
    if (in && (PngSize(in, width, height) || JpegSize(in, width, height))) {
      const std::string truncated = TruncationProblem(path);
      if (!truncated.empty()) CannotRead(path, truncated);
      return;
    }
  }
  // Not imread on a path it cannot open: OpenCV would log a warning to stderr besides our Error.
  if (!Openable(path)) CannotRead(path, WhyUnreadable(path));
  const cv::Mat mat = cv::imread(path, cv::IMREAD_UNCHANGED);
  if (mat.empty()) CannotRead(path, WhyUnreadable(path));
  *width = mat.cols;
  *height = mat.rows;
}

Image LoadImage(const std::string& path) {
  if (!Openable(path)) CannotRead(path, WhyUnreadable(path));
  const std::string truncated = TruncationProblem(path);
  if (!truncated.empty()) CannotRead(path, truncated);
  const cv::Mat mat = cv::imread(path, cv::IMREAD_UNCHANGED);
  if (mat.empty()) CannotRead(path, WhyUnreadable(path));
  double scale = 1.0;  // to 0..255
  switch (mat.depth()) {
    case CV_8U: break;
    case CV_16U: scale = 255.0 / 65535.0; break;
    default: CannotRead(path, "only 8-bit and 16-bit images are supported");
  }
  const int channels = mat.channels();
  if (channels < 1 || channels > 4) {
    CannotRead(path, "unsupported number of channels " + std::to_string(channels));
  }
  cv::Mat values;  // float, 0..255, OpenCV channel order (B, G, R[, A]) or (gray[, alpha])
  mat.convertTo(values, CV_MAKETYPE(CV_32F, channels), scale);

  Image image;
  image.width = mat.cols;
  image.height = mat.rows;
  const size_t n = static_cast<size_t>(image.width) * image.height;
  image.gray.resize(n);
  image.rgb.resize(n * 3);
  auto to_byte = [](float v) {
    return static_cast<uint8_t>(std::lround(std::clamp(v, 0.0f, 255.0f)));
  };
  for (int y = 0; y < image.height; ++y) {
    const float* row = values.ptr<float>(y);
    for (int x = 0; x < image.width; ++x) {
      const size_t i = static_cast<size_t>(y) * image.width + x;
      const float* p = row + static_cast<size_t>(x) * channels;
      float r, g, b;
      if (channels <= 2) {  // gray or gray + alpha: alpha is dropped
        r = g = b = p[0];
        image.gray[i] = p[0];
      } else {
        b = p[0];
        g = p[1];
        r = p[2];
        // In double, so that R = G = B (a gray image stored as colour) gives exactly that value.
        image.gray[i] = static_cast<float>(0.299 * r + 0.587 * g + 0.114 * b);
      }
      image.rgb[3 * i + 0] = to_byte(r);
      image.rgb[3 * i + 1] = to_byte(g);
      image.rgb[3 * i + 2] = to_byte(b);
    }
  }
  return image;
}

Image ResizeImage(const Image& image, int new_width, int new_height) {
  Require(new_width > 0 && new_height > 0,
          "ResizeImage: target size " + std::to_string(new_width) + "x" +
              std::to_string(new_height) + " must be positive");
  Require(image.width > 0 && image.height > 0, "ResizeImage: the input image is empty");
  Image out;
  out.width = new_width;
  out.height = new_height;
  out.gray.resize(static_cast<size_t>(new_width) * new_height);
  out.rgb.resize(static_cast<size_t>(new_width) * new_height * 3);
  const cv::Mat gray_in(image.height, image.width, CV_32FC1, const_cast<float*>(image.gray.data()));
  cv::Mat gray_out(new_height, new_width, CV_32FC1, out.gray.data());
  cv::resize(gray_in, gray_out, gray_out.size(), 0, 0, cv::INTER_AREA);
  if (!image.rgb.empty()) {
    const cv::Mat rgb_in(image.height, image.width, CV_8UC3, const_cast<uint8_t*>(image.rgb.data()));
    cv::Mat rgb_out(new_height, new_width, CV_8UC3, out.rgb.data());
    cv::resize(rgb_in, rgb_out, rgb_out.size(), 0, 0, cv::INTER_AREA);
  }
  return out;
}

}  // namespace sdmvs
