// Decoding to gray: good frames decode exactly, broken ones give an error message, never a crash.
#include "capture/gray_decoder.h"

#include <random>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include "capture/session_reader.h"
#include "tests/capture/session_test_util.h"

namespace hanimcap::capture {
namespace {

using namespace capture::testing;

std::vector<uint8_t> Jpeg(const cv::Mat& img) {
  std::vector<uint8_t> bytes;
  cv::imencode(".jpg", img, bytes, {cv::IMWRITE_JPEG_QUALITY, 90});
  return bytes;
}

TEST(GrayDecoder, JpegAndRaw) {
  GrayDecoder d;
  const cv::Mat img = Pattern(0, 3, 64, 48);
  cv::Mat gray;
  std::string error;
  const auto jpeg = Jpeg(img);
  ASSERT_TRUE(d.Decode(jpeg.data(), jpeg.size(), PixelFormat::kMjpeg, 64, 48, &gray, &error)) << error;
  EXPECT_EQ(MaxAbsDiff(gray, cv::imdecode(jpeg, cv::IMREAD_GRAYSCALE)), 0);
  ASSERT_TRUE(d.Decode(img.data, img.total(), PixelFormat::kGray8, 64, 48, &gray, &error)) << error;
  EXPECT_EQ(MaxAbsDiff(gray, img), 0);
  EXPECT_NE(gray.data, img.data);  // a copy: the frame's bytes may go away
}

TEST(GrayDecoder, BrokenInputIsAnErrorNotACrash) {
  GrayDecoder d;
  const auto jpeg = Jpeg(Pattern(0, 3, 64, 48));
  cv::Mat gray;
  std::string error;

  std::vector<uint8_t> truncated(jpeg.begin(), jpeg.begin() + long(jpeg.size() / 2));
  EXPECT_FALSE(d.Decode(truncated.data(), truncated.size(), PixelFormat::kMjpeg, 64, 48, &gray, &error));
  EXPECT_NE(error.find("JPEG data"), std::string::npos) << error;
  EXPECT_TRUE(gray.empty());

  EXPECT_FALSE(d.Decode(jpeg.data(), jpeg.size(), PixelFormat::kMjpeg, 32, 48, &gray, &error));
  EXPECT_NE(error.find("JPEG is 64x48, the camera's size is 32x48"), std::string::npos) << error;

  const std::vector<uint8_t> text = {'h', 'e', 'l', 'l', 'o'};
  EXPECT_FALSE(d.Decode(text.data(), text.size(), PixelFormat::kMjpeg, 64, 48, &gray, &error));
  EXPECT_NE(error.find("no SOI"), std::string::npos) << error;

  std::vector<uint8_t> header_only(jpeg.begin(), jpeg.begin() + 20);
  EXPECT_FALSE(d.Decode(header_only.data(), header_only.size(), PixelFormat::kMjpeg, 64, 48, &gray, &error));

  EXPECT_FALSE(d.Decode(text.data(), text.size(), PixelFormat::kGray8, 64, 48, &gray, &error));
  EXPECT_NE(error.find("raw gray frame has 5 bytes, expected 3072"), std::string::npos) << error;

  // Random damage anywhere after the header: whatever libjpeg makes of it, no crash, and a
  // failure always comes with a message.
  std::mt19937 rng(7);
  for (int trial = 0; trial < 200; ++trial) {
    std::vector<uint8_t> bad = jpeg;
    for (int k = 0; k < 4; ++k) bad[2 + rng() % (bad.size() - 2)] = uint8_t(rng());
    error.clear();
    if (!d.Decode(bad.data(), bad.size(), PixelFormat::kMjpeg, 64, 48, &gray, &error)) {
      EXPECT_FALSE(error.empty());
      EXPECT_TRUE(gray.empty());
    } else {
      EXPECT_EQ(gray.rows, 48);
    }
  }
  // And it still decodes good data afterwards.
  EXPECT_TRUE(d.Decode(jpeg.data(), jpeg.size(), PixelFormat::kMjpeg, 64, 48, &gray, &error)) << error;
}

class CorruptJpegSession : public TempDirTest {};

// The camera sent a broken JPEG (its checksum is fine: it was recorded as sent). The reader
// reports it, Next() skips it, and the frames around it decode.
TEST_F(CorruptJpegSession, ReportedAndSkipped) {
  const SessionManifest m = Manifest({Camera("cam0", 64, 48, PixelFormat::kMjpeg)});
  {
    SessionWriter w((dir_ / "s").string(), m);
    for (uint64_t seq = 0; seq < 5; ++seq) {
      Frame f = MakeFrame(0, seq, m.cameras[0].info);
      if (seq == 2) f.data.resize(f.data.size() / 3);  // a partial frame off the USB bus
      ASSERT_TRUE(w.Append(0, f));
    }
  }
  SessionReader reader((dir_ / "s").string());
  EXPECT_TRUE(reader.damage().empty());
  std::vector<uint64_t> seqs;
  while (auto f = reader.Next()) {
    EXPECT_FALSE(f->gray.empty());
    seqs.push_back(f->seq);
  }
  EXPECT_EQ(seqs, (std::vector<uint64_t>{0, 1, 3, 4}));
  ASSERT_EQ(reader.decode_failures().size(), 1u);
  EXPECT_EQ(reader.decode_failures()[0].seq, 2u);
  EXPECT_EQ(reader.decode_failures()[0].index, 2u);
  EXPECT_FALSE(reader.decode_failures()[0].what.empty());
  const Frame f = reader.ReadFrame(0, 2);
  EXPECT_TRUE(f.flags & kFlagDecodeError);
  EXPECT_TRUE(f.gray.empty());
  EXPECT_EQ(f.data.size(), MakeFrame(0, 2, m.cameras[0].info).data.size() / 3);
  EXPECT_EQ(reader.decode_failures().size(), 1u);  // reported once
}

}  // namespace
}  // namespace hanimcap::capture
