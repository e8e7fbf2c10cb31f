// Files written so that a failure never leaves a half-written result in place of a good one.
#pragma once

#include <functional>
#include <ostream>
#include <string>

namespace hanimcap {

// Writes through `write` into PATH.tmp, then renames it over PATH. Creates missing parent
// folders. Throws std::runtime_error naming the path on any I/O error; PATH is untouched then.
void WriteFileAtomically(const std::string& path, const std::function<void(std::ostream&)>& write);

// Lower-case extension without the dot ("x3d" for "a/b.X3D"), empty if none.
std::string Extension(const std::string& path);

}  // namespace hanimcap
