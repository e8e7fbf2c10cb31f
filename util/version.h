// hanimcap's version (CMakeLists.txt's project version, compiled in), and the one way every file
// hanimcap writes says what made it: "hanimcap 0.1.0 calibrate".
#pragma once

#include <string>

namespace hanimcap::util {

extern const char kVersion[];  // "0.1.0"

// "hanimcap <version> <job>", e.g. CreatedBy("render") = "hanimcap 0.1.0 render"; "hanimcap
// <version>" for an empty job.
std::string CreatedBy(const std::string& job);

}  // namespace hanimcap::util
