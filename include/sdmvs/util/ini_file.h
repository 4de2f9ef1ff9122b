// INI files for `sdmvs --config`: `[section]` headers and `key = value` lines; '#' or ';'
// start a comment (at the line start, or after white space inside a line). Keys before the
// first header belong to section "". No escapes, no multi-line values.
#pragma once
#include <string>
#include <vector>

namespace sdmvs {

struct IniEntry {
  std::string section;  // as written, without brackets
  std::string key;
  std::string value;    // trimmed; may be empty
  int line = 0;         // 1-based line number in the file
};

// Throws Error("<path>:<line>: ...") for a malformed line, Error("cannot read config file
// '<path>'") when it cannot be opened.
std::vector<IniEntry> ReadIniFile(const std::string& path);
// The same from text; `name` stands for the file in errors.
std::vector<IniEntry> ParseIni(const std::string& text, const std::string& name);

}  // namespace sdmvs
