// What an options struct's Check() (util/option_check.h) says, for the tests that every bad value is
// refused by name and every good one passes.
#pragma once

#include <stdexcept>
#include <string>

namespace hanimcap::capture::check_test {

// The message of the std::invalid_argument `call` throws, or "no exception".
template <typename Call>
std::string InvalidArgumentMessage(const Call& call) {
  try {
    call();
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "no exception";
}

// What `options.Check()` throws, or "no exception" when the options pass.
template <typename Options>
std::string CheckMessage(const Options& options) {
  return InvalidArgumentMessage([&] { options.Check(); });
}

}  // namespace hanimcap::capture::check_test
