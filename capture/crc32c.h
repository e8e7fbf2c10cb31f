// CRC-32C (Castagnoli), the checksum of session frame records. Chosen over zlib's CRC-32 because
// it detects more error patterns at the same cost and needs no extra dependency.
#pragma once

#include <cstddef>
#include <cstdint>

namespace hanimcap::capture {

// The CRC-32C of `size` bytes. Pass a previous result as `crc` to continue over more bytes:
// Crc32c(b, nb, Crc32c(a, na)) == Crc32c(a followed by b). Crc32c("123456789") == 0xE3069283.
// Uses the CPU's crc32 instruction where there is one (x86-64 with SSE 4.2).
uint32_t Crc32c(const void* data, size_t size, uint32_t crc = 0);
// The same by portable tables: what Crc32c falls back to, and what tests hold it to.
uint32_t SoftwareCrc32c(const void* data, size_t size, uint32_t crc = 0);

}  // namespace hanimcap::capture
