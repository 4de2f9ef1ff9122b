// Whitespace-separated tokens of a text file with the line each came from (internal), for
// formats whose records may be laid out freely over lines (MVSNet cams and pair.txt,
// Middlebury *_par.txt); errors name the file and line.
#pragma once
#include <cmath>
#include <filesystem>
#include <fstream>
#include <istream>
#include <string>
#include <vector>

#include "sdmvs/core/error.h"
#include "util/text_parse.h"

namespace sdmvs::text {

class TokenStream {
 public:
  // Tokens of the file at `path`.
  explicit TokenStream(const std::string& path) : path_(path) {
    std::error_code ec;
    if (!std::filesystem::is_regular_file(path, ec)) throw Error("cannot open '" + path + "': no such file");
    std::ifstream in(path);
    if (!in) throw Error("cannot open '" + path + "'");
    ReadTokens(in);
  }
  // Tokens of a stream; `name` is what error messages call it.
  TokenStream(std::istream& in, const std::string& name) : path_(name) { ReadTokens(in); }

  bool AtEnd() const { return next_ >= tokens_.size(); }
  // Line of the next token (or of the end of the file).
  int Line() const { return AtEnd() ? last_line_ : tokens_[next_].line; }
  const std::string& Peek() const { return tokens_[next_].text; }

  std::string Next(const std::string& what) {
    if (AtEnd()) Fail("the file ends where " + what + " was expected");
    return tokens_[next_++].text;
  }
  double NextDouble(const std::string& what) {
    const int line = Line();
    const std::string t = Next(what);
    double v;
    if (!ParseDouble(t, &v)) FailAt(line, "malformed " + what + " '" + t + "'");
    return v;
  }
  int64_t NextInt(const std::string& what, int64_t lo, int64_t hi) {
    const int line = Line();
    const std::string t = Next(what);
    int64_t v;
    if (!ParseInt64(t, &v)) {
      // Accept integers written as floats ("3.0"), which some exporters produce.
      // The range check comes before the cast: converting a double outside int64's range
      // (or NaN) is undefined behaviour.
      double d;
      if (!ParseDouble(t, &d) || std::trunc(d) != d) FailAt(line, "malformed " + what + " '" + t + "'");
      if (!(std::abs(d) <= 9.2e18)) {
        FailAt(line, what + " " + t + " is outside " + std::to_string(lo) + ".." + std::to_string(hi));
      }
      v = static_cast<int64_t>(d);
    }
    if (v < lo || v > hi) {
      FailAt(line, what + " " + std::to_string(v) + " is outside " + std::to_string(lo) + ".." +
                       std::to_string(hi));
    }
    return v;
  }

  [[noreturn]] void Fail(const std::string& why) const { FailAt(Line(), why); }
  [[noreturn]] void FailAt(int line, const std::string& why) const {
    throw Error(path_ + " line " + std::to_string(line) + ": " + why);
  }
  const std::string& Path() const { return path_; }

 private:
  void ReadTokens(std::istream& in) {
    std::string line;
    int number = 0;
    while (std::getline(in, line)) {
      ++number;
      for (std::string& t : text::Tokenize(line)) tokens_.push_back({std::move(t), number});
    }
    if (in.bad()) throw Error("cannot read '" + path_ + "': I/O error");
    last_line_ = number;
  }

  struct Token {
    std::string text;
    int line;
  };
  std::string path_;
  std::vector<Token> tokens_;
  size_t next_ = 0;
  int last_line_ = 0;
};

}  // namespace sdmvs::text
