#include "tools/terminal_observer.h"

#include <unistd.h>

#include <cstdio>

namespace hanimcap::cli {

TerminalObserver::TerminalObserver(bool quiet) : quiet_(quiet) {
  if (quiet_) return;
  observer_.progress = [this](const std::string& step, int done, int total) { LineOf(step).Update(done, total); };
  observer_.end = [this](const std::string& step) {
    if (line_ && step == step_) line_.reset();
  };
  observer_.stage = [this](const std::string& line) {
    line_.reset();
    std::fprintf(stderr, "%s\n", line.c_str());
  };
  // Only where it is seen: composing the recording's status line takes every camera's lock.
  if (::isatty(STDERR_FILENO))
    observer_.status = [this](const std::string& step, const std::string& text) { LineOf(step).Show(text); };
}

TerminalObserver::~TerminalObserver() = default;

Progress& TerminalObserver::LineOf(const std::string& step) {
  if (!line_ || step != step_) {
    line_.reset();  // ends the previous step's line first
    line_ = std::make_unique<Progress>(step, quiet_);
    step_ = step;
  }
  return *line_;
}

}  // namespace hanimcap::cli
