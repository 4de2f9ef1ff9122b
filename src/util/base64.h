// Base64 (RFC 4648, with '=' padding): binary files embedded in text, e.g. PNG images as
// data: URIs in a self-contained HTML page.
#pragma once
#include <cstdint>
#include <string>
#include <vector>

namespace sdmvs {

std::string Base64(const std::vector<uint8_t>& bytes);

}  // namespace sdmvs
