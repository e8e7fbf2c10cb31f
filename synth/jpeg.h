// Grayscale JPEG encoding (libjpeg-turbo), as an MJPEG webcam sends its frames.
#pragma once

#include <cstdint>
#include <vector>

namespace synth {

// Baseline grayscale JPEG of a width * height 8-bit image at quality 1..100. Throws
// std::runtime_error with libjpeg-turbo's message on failure, std::invalid_argument for a bad quality.
std::vector<uint8_t> EncodeGrayJpeg(const uint8_t* gray, int width, int height, int quality);

}  // namespace synth
