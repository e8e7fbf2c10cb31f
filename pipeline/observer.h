// What a long job tells its caller while it runs, since libraries print nothing: how far a step has
// come (for a progress display), a line for each finished stage, and a status line rewritten in
// place (the recording's). The command line draws them on the terminal (tools/terminal_observer.h);
// an empty Observer, as tests and --quiet use, shows nothing.
#pragma once

#include <functional>
#include <string>

namespace hanimcap::pipeline {

struct Observer {
  // `done` of `total` items of the step labelled `step` ("detect", "render cam0"); done == total
  // ends the step.
  std::function<void(const std::string& step, int done, int total)> progress;
  // The step is over, also when it stopped short of `total` (frames skipped as undecodable).
  std::function<void(const std::string& step)> end;
  // A finished stage, as a whole line ("calibrate: intrinsics of cam0: RMS 0.089 px ...").
  std::function<void(const std::string& line)> stage;
  // The step's status line, rewritten in place ("12.0 s  cam0 30.0 fps 0 drop ...").
  std::function<void(const std::string& step, const std::string& text)> status;

  void Progress(const std::string& step, int done, int total) const {
    if (progress) progress(step, done, total);
  }
  void End(const std::string& step) const {
    if (end) end(step);
  }
  void Stage(const std::string& line) const {
    if (stage) stage(line);
  }
  void Status(const std::string& step, const std::string& text) const {
    if (status) status(step, text);
  }
  // Whether anyone shows the status line: composing one costs locks on every camera.
  bool shows_status() const { return static_cast<bool>(status); }
};

}  // namespace hanimcap::pipeline
