// Image loading: any format OpenCV reads (8/16-bit, gray, gray+alpha, RGB, RGBA), converted to
// the float grayscale 0..255 that matching uses and the 8-bit RGB that fusion colours with.
#pragma once
#include <cstdint>
#include <string>
#include <vector>

namespace sdmvs {

struct Image {
  int width = 0;
  int height = 0;
  std::vector<float> gray;    // width * height, row-major, 0..255
  std::vector<uint8_t> rgb;   // width * height * 3, interleaved R, G, B
};

// Reads `path`; throws Error("cannot read image '<path>': ...") when missing or corrupt, and
// when a PNG or JPEG file lacks its end marker (truncated: decoders would fill the rest grey).
Image LoadImage(const std::string& path);

// Width and height of the image file at `path`, from the header for PNG and JPEG (no
// decoding; a truncated PNG or JPEG is an Error too), else by decoding it; throws
// Error("cannot read image '<path>': ...").
void ReadImageSize(const std::string& path, int* width, int* height);

// Area-resamples to new_width x new_height (both > 0).
Image ResizeImage(const Image& image, int new_width, int new_height);

}  // namespace sdmvs
