// What an options struct's Check() throws when a field holds a value the code cannot work with: the
// struct and field, the value, and the rule, so that the message alone tells the caller what to
// change ("TagDetectorOptions::quad_decimate = 0: must be at least 1").
#pragma once

#include <cmath>
#include <ios>
#include <sstream>
#include <stdexcept>
#include <string_view>

namespace hanimcap::util {

// The rules most thresholds and sigmas obey; NaN and infinity obey neither.
inline bool IsPositiveFinite(double v) { return std::isfinite(v) && v > 0; }
inline bool IsFiniteNotNegative(double v) { return std::isfinite(v) && v >= 0; }

// Throws std::invalid_argument "<field> = <value>: <rule>" unless `holds`. `field` names the struct
// as well ("IntrinsicsOptions::max_views"); `rule` says what is allowed ("must be at least 4").
template <typename T>
void CheckOption(bool holds, std::string_view field, const T& value, std::string_view rule) {
  if (holds) return;
  std::ostringstream text;
  text << std::boolalpha << field << " = " << value << ": " << rule;
  throw std::invalid_argument(text.str());
}

}  // namespace hanimcap::util
