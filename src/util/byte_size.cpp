#include "sdmvs/util/byte_size.h"

#include <cctype>
#include <cmath>
#include <cstdio>

#include "sdmvs/core/error.h"

namespace sdmvs {

uint64_t ParseByteSize(const std::string& text, const std::string& what) {
  const std::string usage = what + " '" + text +
                            "': expected a byte count such as 1073741824, 512M or 2G (K, M, G, T "
                            "are powers of 1024)";
  size_t pos = 0;
  while (pos < text.size() && (std::isdigit(static_cast<unsigned char>(text[pos])) || text[pos] == '.')) ++pos;
  const std::string number = text.substr(0, pos);
  if (number.empty() || number == "." || number.find('.') != number.rfind('.')) throw Error(usage);
  std::string suffix;
  for (size_t i = pos; i < text.size(); ++i) {
    suffix += static_cast<char>(std::toupper(static_cast<unsigned char>(text[i])));
  }
  if (suffix.size() >= 2 && suffix.back() == 'B') suffix.pop_back();  // "MB", "MiB"
  if (suffix.size() == 2 && suffix[1] == 'I') suffix.pop_back();        // "Mi"
  if (suffix == "B") suffix.clear();
  int power = 0;
  if (suffix == "K") power = 1;
  else if (suffix == "M") power = 2;
  else if (suffix == "G") power = 3;
  else if (suffix == "T") power = 4;
  else if (!suffix.empty()) throw Error(usage);
  const double value = std::strtod(number.c_str(), nullptr) * std::pow(1024.0, power);
  if (!std::isfinite(value) || value >= 1.8e19) throw Error(what + " '" + text + "': too large");
  return static_cast<uint64_t>(value + 0.5);
}

std::string FormatBytes(uint64_t bytes) {
  char text[32];
  const double mib = static_cast<double>(bytes) / (1024.0 * 1024.0);
  if (mib < 10240.0) {
    std::snprintf(text, sizeof(text), "%.1f MiB", mib);
  } else {
    std::snprintf(text, sizeof(text), "%.1f GiB", mib / 1024.0);
  }
  return text;
}

}  // namespace sdmvs
