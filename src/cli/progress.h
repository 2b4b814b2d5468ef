// A progress bar on stderr for long commands (meshes, epochs): one line redrawn in place on a
// terminal, plain lines otherwise (logs, CI).
#pragma once

#include <unistd.h>

#include <chrono>
#include <cstdint>
#include <cstdio>
#include <string>

namespace texsal::cli {

inline std::string format_seconds(double s) {
  char buf[32];
  if (s < 1.0) {
    std::snprintf(buf, sizeof buf, "%.0f ms", s * 1e3);
  } else if (s < 120.0) {
    std::snprintf(buf, sizeof buf, "%.2f s", s);
  } else {
    std::snprintf(buf, sizeof buf, "%dm%02ds", static_cast<int>(s) / 60, static_cast<int>(s) % 60);
  }
  return buf;
}

class Progress {
 public:
  /// `enabled` false prints only warnings and the per-step lines of a single item.
  Progress(std::string label, int64_t total, bool enabled)
      : label_(std::move(label)),
        total_(total),
        enabled_(enabled),
        tty_(isatty(2) != 0),
        start_(std::chrono::steady_clock::now()) {}

  /// One item done; `what` describes it.
  void step(const std::string& what) {
    ++done_;
    const double elapsed = seconds();
    if (!enabled_) {
      std::fprintf(stderr, "%s\n", what.c_str());
      return;
    }
    const double eta = done_ < total_ ? elapsed / done_ * (total_ - done_) : 0.0;
    constexpr int kWidth = 24;
    const int filled = static_cast<int>(kWidth * done_ / (total_ > 0 ? total_ : 1));
    std::string bar(filled, '#');
    bar.append(kWidth - filled, '.');
    std::fprintf(stderr, "%s%s [%s] %lld/%lld %s, eta %s  %s%s", tty_ ? "\r\033[K" : "",
                 label_.c_str(), bar.c_str(), static_cast<long long>(done_),
                 static_cast<long long>(total_), format_seconds(elapsed).c_str(),
                 format_seconds(eta).c_str(), what.c_str(), tty_ ? "" : "\n");
    std::fflush(stderr);
  }
  void warn(const std::string& message) {
    std::fprintf(stderr, "%stexsal: warning: %s\n", tty_ && enabled_ && done_ > 0 ? "\r\033[K" : "",
                 message.c_str());
  }
  void finish() {
    if (enabled_ && tty_) std::fprintf(stderr, "\n");
  }
  double seconds() const {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  }

 private:
  std::string label_;
  int64_t total_ = 0, done_ = 0;
  bool enabled_ = false, tty_ = false;
  std::chrono::steady_clock::time_point start_;
};

}  // namespace texsal::cli
