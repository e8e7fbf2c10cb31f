// Whole-file reads, and writes that never leave a half-written file in place of a good one.
#pragma once

#include <functional>
#include <ostream>
#include <string>

namespace hanimcap::util {

// Throws FormatError(path, 0, ...) when the file is missing, a folder, or unreadable.
std::string ReadTextFile(const std::string& path);

// Writes through `write` into PATH.tmp, then renames it over PATH; creates missing parent folders.
// Throws std::runtime_error naming the path on any I/O error, leaving PATH as it was.
void WriteFileAtomically(const std::string& path, const std::function<void(std::ostream&)>& write);
void WriteTextFileAtomically(const std::string& path, const std::string& text);

// Lower-case extension without the dot ("x3d" for "a/b.X3D"), empty if none.
std::string Extension(const std::string& path);

}  // namespace hanimcap::util
