// A deliberately small INI reader: enough for option files, strict about everything else so
// that a typo is reported with its line instead of being ignored.
#include "sdmvs/util/ini_file.h"

#include <fstream>
#include <sstream>

#include "sdmvs/core/error.h"

namespace sdmvs {
namespace {

std::string Trim(const std::string& text) {
  const char* space = " \t\r\n\f\v";
  const size_t begin = text.find_first_not_of(space);
  if (begin == std::string::npos) return "";
  const size_t end = text.find_last_not_of(space);
  return text.substr(begin, end - begin + 1);
}

// Drops a comment: '#' or ';' at the start or preceded by white space.
std::string StripComment(const std::string& line) {
  for (size_t i = 0; i < line.size(); ++i) {
    const bool after_space = i == 0 || line[i - 1] == ' ' || line[i - 1] == '\t';
    if ((line[i] == '#' || line[i] == ';') && after_space) {
      return line.substr(0, i);
    }
  }
  return line;
}

bool IsKeyChar(char c) {
  return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_' ||
         c == '.' || c == '-';
}

}  // namespace

std::vector<IniEntry> ParseIni(const std::string& text, const std::string& name) {
  std::vector<IniEntry> entries;
  std::istringstream in(text);
  std::string raw;
  std::string section;
  int line_number = 0;
  while (std::getline(in, raw)) {
    ++line_number;
    const std::string where = name + ":" + std::to_string(line_number) + ": ";
    if (line_number == 1 && raw.compare(0, 3, "\xEF\xBB\xBF") == 0) raw.erase(0, 3);  // BOM
    const std::string line = Trim(StripComment(raw));
    if (line.empty()) continue;
    if (line.front() == '[') {
      Require(line.back() == ']', where + "section header '" + line + "' lacks its closing ']'");
      section = Trim(line.substr(1, line.size() - 2));
      Require(!section.empty(), where + "empty section name '[]'");
      for (char c : section) {
        Require(IsKeyChar(c), where + "section name '" + section + "' has a bad character '" +
                                  std::string(1, c) + "'");
      }
      continue;
    }
    const size_t equals = line.find('=');
    Require(equals != std::string::npos,
            where + "expected 'key = value' or '[section]', found '" + line + "'");
    IniEntry entry;
    entry.section = section;
    entry.key = Trim(line.substr(0, equals));
    entry.value = Trim(line.substr(equals + 1));
    entry.line = line_number;
    Require(!entry.key.empty(), where + "missing key before '='");
    for (char c : entry.key) {
      Require(IsKeyChar(c), where + "key '" + entry.key + "' has a bad character '" +
                                std::string(1, c) + "'");
    }
    // Quotes are allowed around a value (for paths with spaces) and removed.
    if (entry.value.size() >= 2 && (entry.value.front() == '"' || entry.value.front() == '\'') &&
        entry.value.back() == entry.value.front()) {
      entry.value = entry.value.substr(1, entry.value.size() - 2);
    }
    entries.push_back(std::move(entry));
  }
  return entries;
}

std::vector<IniEntry> ReadIniFile(const std::string& path) {
  std::ifstream file(path, std::ios::binary);
  Require(static_cast<bool>(file), "cannot read config file '" + path + "'");
  std::ostringstream text;
  text << file.rdbuf();
  Require(!file.bad(), "cannot read config file '" + path + "'");
  return ParseIni(text.str(), path);
}

}  // namespace sdmvs
