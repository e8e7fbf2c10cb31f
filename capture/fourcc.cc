#include "capture/fourcc.h"

namespace hanimcap::capture {

std::string FourccName(uint32_t fourcc) {
  std::string s(4, ' ');
  for (int i = 0; i < 4; ++i) s[i] = static_cast<char>((fourcc >> (8 * i)) & 0xff);
  return s;
}

std::string OpenCvFourccName(double cap_prop_fourcc) {
  const auto v = static_cast<uint32_t>(cap_prop_fourcc);
  std::string s;
  for (const char c : FourccName(v)) s += (c >= 32 && c < 127) ? c : '?';
  return v ? s : "unknown";
}

}  // namespace hanimcap::capture
