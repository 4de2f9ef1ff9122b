// Strict parsing of whitespace-separated text records (internal): a token must be consumed
// completely by the number parser, so "1.5x" or "" is an error rather than a silent 1.5 or 0.
#pragma once
#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <string>
#include <vector>

namespace sdmvs::text {

inline std::vector<std::string> Tokenize(const std::string& line) {
  std::vector<std::string> tokens;
  size_t i = 0;
  const size_t n = line.size();
  auto is_space = [](char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\n' || c == '\v' || c == '\f'; };
  while (i < n) {
    while (i < n && is_space(line[i])) ++i;
    const size_t start = i;
    while (i < n && !is_space(line[i])) ++i;
    if (i > start) tokens.emplace_back(line, start, i - start);
  }
  return tokens;
}

// Trims leading and trailing white space (including the '\r' of Windows line ends).
inline std::string Trim(const std::string& s) {
  const char* ws = " \t\r\n\v\f";
  const size_t b = s.find_first_not_of(ws);
  if (b == std::string::npos) return "";
  const size_t e = s.find_last_not_of(ws);
  return s.substr(b, e - b + 1);
}

// The items of a comma-separated list, as std::getline with ',' reads them: "a,b,,c," -> a, b,
// c (with keep_empty: a, b, "", c; a last comma ends the list either way).
inline std::vector<std::string> SplitList(const std::string& text, bool keep_empty = false) {
  std::vector<std::string> items;
  size_t start = 0;
  while (start < text.size()) {
    const size_t comma = std::min(text.find(',', start), text.size());
    std::string item = text.substr(start, comma - start);
    if (keep_empty || !item.empty()) items.push_back(std::move(item));
    start = comma + 1;
  }
  return items;
}

inline bool ParseDouble(const std::string& token, double* value) {
  if (token.empty()) return false;
  errno = 0;
  char* end = nullptr;
  const double v = std::strtod(token.c_str(), &end);
  if (end != token.c_str() + token.size() || errno == ERANGE) {
    // ERANGE on underflow still gives a usable (denormal or zero) value.
    if (!(end == token.c_str() + token.size() && errno == ERANGE && std::abs(v) < 1.0)) return false;
  }
  *value = v;
  return true;
}

inline bool ParseInt64(const std::string& token, int64_t* value) {
  if (token.empty()) return false;
  errno = 0;
  char* end = nullptr;
  const long long v = std::strtoll(token.c_str(), &end, 10);
  if (end != token.c_str() + token.size() || errno == ERANGE) return false;
  *value = v;
  return true;
}

}  // namespace sdmvs::text
