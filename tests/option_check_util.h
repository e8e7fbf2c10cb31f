// What an options struct's Check() (util/option_check.h) throws, for the tests that every bad value
// is refused with a message naming its field and every good one passes.
#pragma once

#include <stdexcept>
#include <string>

namespace hanimcap::test_util {

// The message of the std::invalid_argument `call` throws, or "" when it throws none.
template <typename Call>
std::string InvalidArgumentMessage(const Call& call) {
  try {
    call();
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "";
}

// What `options.Check()` throws, or "" when the options pass.
template <typename Options>
std::string CheckMessage(const Options& options) {
  return InvalidArgumentMessage([&] { options.Check(); });
}

// CheckMessage of default Options once `change(options)` has set a field: one bad field's message.
template <typename Options, typename Change>
std::string CheckMessageWith(Change change) {
  Options options;
  change(options);
  return CheckMessage(options);
}

}  // namespace hanimcap::test_util
