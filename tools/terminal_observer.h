// A pipeline's Observer (pipeline/observer.h) drawn on the terminal: its progress and status lines
// rewritten in place on stderr when stderr is a terminal (tools/progress.h), its stage lines on
// stderr always; nothing at all when quiet.
#pragma once

#include <memory>
#include <string>

#include "pipeline/observer.h"
#include "tools/progress.h"

namespace hanimcap::cli {

class TerminalObserver {
 public:
  explicit TerminalObserver(bool quiet);
  ~TerminalObserver();  // ends a line left open
  TerminalObserver(const TerminalObserver&) = delete;
  TerminalObserver& operator=(const TerminalObserver&) = delete;

  // Calls back into this object: it must outlive the pipeline call.
  const pipeline::Observer& observer() const { return observer_; }

 private:
  // The progress line of `step`, a new one when the step changes.
  Progress& LineOf(const std::string& step);

  bool quiet_;
  std::string step_;
  std::unique_ptr<Progress> line_;
  pipeline::Observer observer_;
};

}  // namespace hanimcap::cli
