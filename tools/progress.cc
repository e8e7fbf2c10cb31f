#include "tools/progress.h"

#include <unistd.h>

#include <cstdio>
#include <utility>

namespace hanimcap::cli {

Progress::Progress(std::string label, bool quiet)
    : label_(std::move(label)), enabled_(!quiet && ::isatty(STDERR_FILENO)) {}

Progress::~Progress() { Finish(); }

void Progress::Update(int done, int total) {
  if (!enabled_) return;
  const auto now = std::chrono::steady_clock::now();
  if (done <= 1) first_ = now;
  if (done != total && done > 1 && now - last_draw_ < std::chrono::milliseconds(100)) return;
  last_draw_ = now;
  const double elapsed = std::chrono::duration<double>(now - first_).count();
  const double rate = done > 1 && elapsed > 0 ? (done - 1) / elapsed : 0;
  if (rate > 0) {
    std::fprintf(stderr, "\r%s: %d/%d frames  %.1f frames/s  ETA %.0f s   ", label_.c_str(), done, total, rate,
                 (total - done) / rate);
  } else {
    std::fprintf(stderr, "\r%s: %d/%d frames   ", label_.c_str(), done, total);
  }
  open_ = true;
  if (done == total) Finish();
  std::fflush(stderr);
}

void Progress::Show(const std::string& text) {
  if (!enabled_) return;
  std::fprintf(stderr, "\r%s: %s%*s", label_.c_str(), text.c_str(),
               text.size() < shown_ ? static_cast<int>(shown_ - text.size()) : 0, "");
  shown_ = text.size();
  open_ = true;
  std::fflush(stderr);
}

void Progress::Finish() {
  if (!open_) return;
  std::fprintf(stderr, "\n");
  std::fflush(stderr);
  open_ = false;
}

}  // namespace hanimcap::cli
