// What an options struct's Check() throws, for the calib tests of each Check(): the message to
// compare with the one util::CheckOption writes.
#pragma once

#include <stdexcept>
#include <string>

namespace hanimcap::calib_test {

// The message of the std::invalid_argument that `call` throws, or "no exception".
template <typename Call>
std::string InvalidArgumentMessage(Call call) {
  try {
    call();
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "no exception";
}

// What Options::Check() throws once `change` has set a field of the default options.
template <typename Options, typename Change>
std::string CheckMessage(Change change) {
  Options options;
  change(options);
  return InvalidArgumentMessage([&] { options.Check(); });
}

}  // namespace hanimcap::calib_test
