// "frames done/total, rate, ETA" on one line of the terminal, rewritten in place: what every long
// hanimcap command shows while it works (docs/ARCHITECTURE.md: on a terminal only, never when piped or quiet).
#pragma once

#include <chrono>
#include <string>

namespace hanimcap::cli {

class Progress {
 public:
  // `label` starts the line ("render", "detect"). Disabled when `quiet` or stderr is not a terminal.
  Progress(std::string label, bool quiet);
  ~Progress();  // ends the line if one is open
  Progress(const Progress&) = delete;
  Progress& operator=(const Progress&) = delete;

  // The rate is measured from the first item on: setup before it (a camera's ray map, a decoder)
  // would skew it. Redraws at most ten times a second, and always for the last item.
  void Update(int done, int total);
  // A status line of one's own ("rec 12 s  cam0 30.0 fps ..."), rewritten in place, padded to clear
  // a longer previous one.
  void Show(const std::string& text);
  // Ends the line; for work that stops short of `total` (frames skipped as corrupt).
  void Finish();

  bool enabled() const { return enabled_; }

 private:
  std::string label_;
  bool enabled_;
  bool open_ = false;  // a line is on screen without its newline
  size_t shown_ = 0;   // length of the last Show() line
  std::chrono::steady_clock::time_point first_, last_draw_;
};

}  // namespace hanimcap::cli
