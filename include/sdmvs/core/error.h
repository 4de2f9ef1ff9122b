// Error: the one exception type that reaches the user. Its message is a single line that
// names the file or option at fault; the CLI prints it and exits non-zero.
#pragma once
#include <stdexcept>
#include <string>

namespace sdmvs {

class Error : public std::runtime_error {
 public:
  explicit Error(const std::string& message) : std::runtime_error(message) {}
};

// An error in what the user asked for (an unknown option value, a bad --config line, a
// subcommand launched under mpirun that runs in one process): the CLI exits with 2, as for a
// parse error, instead of 1.
class UsageError : public Error {
 public:
  using Error::Error;
};

// Throws Error(message) when condition is false.
inline void Require(bool condition, const std::string& message) {
  if (!condition) throw Error(message);
}

}  // namespace sdmvs
