// What an options struct's Check() throws, for the tests that a bad value names its field (the synth
// and solve tests).
#pragma once

#include <stdexcept>
#include <string>

namespace hanimcap::synth_test {

// The message of the std::invalid_argument `options.Check()` throws, or "" when it passes.
template <typename Options>
std::string CheckMessage(const Options& options) {
  try {
    options.Check();
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "";
}

// CheckMessage of default options with `change(options)` applied: the message of one bad field.
template <typename Options, typename Change>
std::string CheckMessageWith(Change change) {
  Options options;
  change(options);
  return CheckMessage(options);
}

}  // namespace hanimcap::synth_test
