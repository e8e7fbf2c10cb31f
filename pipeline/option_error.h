// The error a pipeline throws when an option it was given does not fit its input (a --world that
// is no camera of the session, a motion file whose extension names no format): the caller's to
// change, where any other exception is the job failing on its input. The command line exits 2 for
// it, as for a wrong command line.
#pragma once

#include <stdexcept>
#include <string>
#include <utility>

namespace hanimcap::pipeline {

class OptionError : public std::invalid_argument {
 public:
  // `option`: the option's name as the command line spells it ("world", "out"); `message`: the
  // whole message, naming the value and what would fit.
  OptionError(std::string option, const std::string& message)
      : std::invalid_argument(message), option_(std::move(option)) {}
  const std::string& option() const { return option_; }

 private:
  std::string option_;
};

}  // namespace hanimcap::pipeline
