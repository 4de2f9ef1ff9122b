// Progress: "[i/N] name ... 1.23 s" lines on stdout, and on a TTY a one-line bar with ETA on
// stderr that is redrawn in place.
#pragma once
#include <chrono>
#include <string>

namespace sdmvs {

class Progress {
 public:
  Progress(int total, std::string label, bool quiet = false);
  // Reports that item `name` finished after `seconds`; advances the counter.
  void Done(const std::string& name, double seconds, const std::string& extra = "");
  void Finish();

 private:
  int total_;
  int done_ = 0;
  std::string label_;
  bool quiet_;
  bool tty_;
  std::chrono::steady_clock::time_point start_;
};

}  // namespace sdmvs
