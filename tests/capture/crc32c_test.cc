// CRC-32C against the published check value and the incremental form the reader relies on.
#include "capture/crc32c.h"

#include <cstring>
#include <vector>

#include <gtest/gtest.h>

namespace hanimcap::capture {
namespace {

TEST(Crc32c, CheckValue) {
  EXPECT_EQ(Crc32c("123456789", 9), 0xE3069283u);  // the standard check value (RFC 3720 / iSCSI)
  EXPECT_EQ(Crc32c("", 0), 0u);
  const std::vector<uint8_t> zeros(32, 0);
  EXPECT_EQ(Crc32c(zeros.data(), zeros.size()), 0x8A9136AAu);  // RFC 3720 B.4: 32 bytes of zeros
  const std::vector<uint8_t> ones(32, 0xff);
  EXPECT_EQ(Crc32c(ones.data(), ones.size()), 0x62A8AB43u);  // RFC 3720 B.4: 32 bytes of 0xff
}

TEST(Crc32c, IncrementalEqualsWholeAtEverySplit) {
  std::vector<uint8_t> data(1000);
  for (size_t i = 0; i < data.size(); ++i) data[i] = uint8_t(i * 131 + 7);
  const uint32_t whole = Crc32c(data.data(), data.size());
  for (size_t split : {0, 1, 7, 8, 9, 500, 999, 1000})
    EXPECT_EQ(Crc32c(data.data() + split, data.size() - split, Crc32c(data.data(), split)), whole) << split;
}

TEST(Crc32c, HardwareAndTablesAgreeAtEveryLengthAndAlignment) {
  std::vector<uint8_t> data(300);
  for (size_t i = 0; i < data.size(); ++i) data[i] = uint8_t(i * 197 + 3);
  for (size_t start = 0; start < 9; ++start)
    for (size_t n = 0; start + n <= data.size(); n += 7)
      ASSERT_EQ(Crc32c(data.data() + start, n, 0x1234u), SoftwareCrc32c(data.data() + start, n, 0x1234u))
          << start << " " << n;
  EXPECT_EQ(SoftwareCrc32c("123456789", 9), 0xE3069283u);
}

TEST(Crc32c, EveryBitFlipChangesIt) {
  std::vector<uint8_t> data(100, 0x5a);
  const uint32_t before = Crc32c(data.data(), data.size());
  for (size_t byte = 0; byte < data.size(); ++byte)
    for (int bit = 0; bit < 8; ++bit) {
      data[byte] ^= uint8_t(1 << bit);
      EXPECT_NE(Crc32c(data.data(), data.size()), before);
      data[byte] ^= uint8_t(1 << bit);
    }
}

}  // namespace
}  // namespace hanimcap::capture
