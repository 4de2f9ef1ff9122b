// Progress lines on stdout and, when stderr is a terminal, a bar with ETA redrawn in place.
#include "sdmvs/util/progress.h"

#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <iostream>
#include <sstream>

namespace sdmvs {
namespace {

constexpr int kBarWidth = 30;

std::string FormatSeconds(double seconds) {
  char text[32];
  std::snprintf(text, sizeof(text), "%.2f s", seconds);
  return text;
}

// "1 h 02 min", "3 min 05 s", "12 s": an ETA does not need more precision.
std::string FormatDuration(double seconds) {
  const long total = std::max(0L, static_cast<long>(seconds + 0.5));
  char text[48];
  if (total >= 3600) {
    std::snprintf(text, sizeof(text), "%ld h %02ld min", total / 3600, (total % 3600) / 60);
  } else if (total >= 60) {
    std::snprintf(text, sizeof(text), "%ld min %02ld s", total / 60, total % 60);
  } else {
    std::snprintf(text, sizeof(text), "%ld s", total);
  }
  return text;
}

// Blanks the bar line so that a stdout line printed to the same terminal starts clean.
void ClearBar() { std::fputs("\r\033[K", stderr); }

}  // namespace

Progress::Progress(int total, std::string label, bool quiet)
    : total_(std::max(0, total)),
      label_(std::move(label)),
      quiet_(quiet),
      tty_(!quiet && isatty(2) != 0),
      start_(std::chrono::steady_clock::now()) {}

void Progress::Done(const std::string& name, double seconds, const std::string& extra) {
  ++done_;
  if (quiet_) return;
  if (tty_) {
    ClearBar();
    std::fflush(stderr);
  }
  std::ostringstream line;
  line << "[" << done_ << "/" << total_ << "] ";
  if (!label_.empty()) line << label_ << " ";
  line << name << " ... " << FormatSeconds(seconds);
  if (!extra.empty()) line << "  " << extra;
  std::cout << line.str() << std::endl;  // flushed: a log must not lag behind the bar

  if (!tty_ || total_ == 0) return;
  const double elapsed =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  const double fraction = std::min(1.0, static_cast<double>(done_) / total_);
  const int filled = static_cast<int>(fraction * kBarWidth + 0.5);
  std::string bar = "\r" + (label_.empty() ? std::string() : label_ + " ") + "[" +
                    std::string(filled, '#') + std::string(kBarWidth - filled, '-') + "] " +
                    std::to_string(done_) + "/" + std::to_string(total_);
  if (done_ < total_) {
    bar += "  ETA " + FormatDuration(elapsed / done_ * (total_ - done_));
  }
  bar += "  elapsed " + FormatDuration(elapsed);
  std::fputs(bar.c_str(), stderr);
  std::fflush(stderr);
}

void Progress::Finish() {
  if (tty_) {
    ClearBar();
    std::fflush(stderr);
  }
}

}  // namespace sdmvs
