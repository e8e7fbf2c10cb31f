#include "synth/jpeg.h"

#include <memory>
#include <stdexcept>
#include <string>

#include <turbojpeg.h>

namespace synth {

std::vector<uint8_t> EncodeGrayJpeg(const uint8_t* gray, int width, int height, int quality) {
  if (quality < 1 || quality > 100) throw std::invalid_argument("JPEG quality must be 1-100, got " + std::to_string(quality));
  std::unique_ptr<void, int (*)(tjhandle)> handle(tjInitCompress(), tjDestroy);
  if (!handle) throw std::runtime_error(std::string("cannot start the JPEG encoder: ") + tjGetErrorStr());
  unsigned char* out = nullptr;
  unsigned long size = 0;
  // The accurate integer DCT: the fast one costs a little edge precision, which is what tags need.
  if (tjCompress2(handle.get(), gray, width, 0, height, TJPF_GRAY, &out, &size, TJSAMP_GRAY, quality,
                  TJFLAG_ACCURATEDCT) != 0) {
    const std::string message = tjGetErrorStr2(handle.get());
    tjFree(out);
    throw std::runtime_error("JPEG encoding failed: " + message);
  }
  std::vector<uint8_t> bytes(out, out + size);
  tjFree(out);
  return bytes;
}

}  // namespace synth
