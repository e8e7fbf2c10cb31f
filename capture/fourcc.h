// Pixel format codes (V4L2's, OpenCV's CAP_PROP_FOURCC) as the four characters people know them by
// ("MJPG", "YUYV", "avc1"), for messages, device descriptions and import statistics.
#pragma once

#include <cstdint>
#include <string>

namespace hanimcap::capture {

// The code's four bytes, lowest first, as they are (a driver's code is printed as it gave it).
std::string FourccName(uint32_t fourcc);

// OpenCV's CAP_PROP_FOURCC (a double holding the code): the four bytes with anything unprintable
// as '?', and "unknown" for 0 (the backend did not say).
std::string OpenCvFourccName(double cap_prop_fourcc);

}  // namespace hanimcap::capture
