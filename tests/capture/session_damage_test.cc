// Truncated and corrupted frame files: the reader reports what is wrong, where, and keeps every
// frame before the damage (and after it, where it can find the next valid record).
#include <gtest/gtest.h>

#include "capture/session_reader.h"
#include "tests/capture/session_test_util.h"

namespace hanimcap::capture {
namespace {

using namespace capture::testing;

class SessionDamage : public TempDirTest {
 protected:
  static constexpr int kFrames = 6;

  void SetUp() override {
    TempDirTest::SetUp();
    manifest_ = Manifest({Camera("cam0", 40, 30, PixelFormat::kGray8), Camera("cam1", 64, 48, PixelFormat::kMjpeg)});
    WriteSession(dir_ / "s", manifest_, kFrames);
    SessionReader reader(path());
    for (int c = 0; c < 2; ++c) offsets_.push_back(Offsets(reader, c));
    original_ = ReadBytes(file(1));
  }

  static std::vector<uint64_t> Offsets(const SessionReader& r, int camera) {
    std::vector<uint64_t> v;
    for (const RecordInfo& rec : r.records(camera)) v.push_back(rec.offset);
    v.push_back(r.file_size(camera));  // the end of the last record
    return v;
  }

  std::string path() const { return (dir_ / "s").string(); }
  fs::path file(int camera) const { return dir_ / "s" / ("cam" + std::to_string(camera) + ".frames"); }

  // The frames the reader has for `camera` are exactly these seqs, with the original bytes.
  void ExpectFrames(SessionReader& reader, int camera, const std::vector<uint64_t>& seqs) {
    ASSERT_EQ(reader.num_frames(camera), seqs.size());
    for (size_t i = 0; i < seqs.size(); ++i) {
      const Frame f = reader.ReadFrame(camera, i);
      EXPECT_EQ(f.seq, seqs[i]);
      EXPECT_EQ(f.data, MakeFrame(camera, seqs[i], reader.cameras()[camera]).data) << "frame " << i;
      EXPECT_FALSE(f.gray.empty());
    }
  }

  SessionManifest manifest_;
  std::vector<std::vector<uint64_t>> offsets_;
  std::vector<uint8_t> original_;  // cam1.frames as written
};

TEST_F(SessionDamage, TruncatedAtEveryKindOfPlaceKeepsTheFramesBefore) {
  const std::vector<uint64_t>& off = offsets_[1];
  struct Cut {
    uint64_t size;
    size_t frames_left;
    const char* what;  // in the damage text; nullptr: a clean cut between records
  };
  const std::vector<Cut> cuts = {
      {off[4], 4, nullptr},  // exactly between records: nothing torn
      {off[4] + 1, 4, "torn last record: 1 of 48 header bytes"},
      {off[4] + 47, 4, "torn last record: 47 of 48 header bytes"},
      {off[4] + 48, 4, "torn last record (seq 4): payload has 0 of"},
      {off[4] + 100, 4, "torn last record (seq 4): payload has 52 of"},
      {off[6] - 1, 5, "torn last record (seq 5)"},
      {off[0] + 20, 0, "torn last record: 20 of 48"},
  };
  for (const Cut& cut : cuts) {
    SCOPED_TRACE("cut at " + std::to_string(cut.size));
    WriteBytes(file(1), original_);
    fs::resize_file(file(1), cut.size);
    SessionReader reader(path());
    std::vector<uint64_t> seqs;
    for (size_t i = 0; i < cut.frames_left; ++i) seqs.push_back(i);
    ExpectFrames(reader, 1, seqs);
    ExpectFrames(reader, 0, {0, 1, 2, 3, 4, 5});  // the other camera is untouched
    if (!cut.what) {
      EXPECT_TRUE(reader.damage().empty());
      continue;
    }
    ASSERT_EQ(reader.damage().size(), 1u);
    const Damage& d = reader.damage()[0];
    EXPECT_EQ(d.camera, 1);
    EXPECT_EQ(d.offset, off[cut.frames_left]);
    EXPECT_NE(d.what.find(cut.what), std::string::npos) << d.what;
  }
}

TEST_F(SessionDamage, CutInsideTheFileHeaderIsReported) {
  for (uint64_t size : {0, 5, 30}) {
    WriteBytes(file(1), original_);
    fs::resize_file(file(1), size);
    SessionReader reader(path());
    EXPECT_EQ(reader.num_frames(1), 0u);
    ASSERT_EQ(reader.damage().size(), 1u) << size;
    EXPECT_EQ(reader.damage()[0].offset, 0u);
    EXPECT_NE(reader.damage()[0].what.find(size == 0 ? "empty frame file" : "bad frame file header"), std::string::npos)
        << reader.damage()[0].what;
  }
}

TEST_F(SessionDamage, FlippedPayloadByteLosesThatFrameOnly) {
  const std::vector<uint64_t>& off = offsets_[1];
  std::vector<uint8_t> bytes = original_;
  bytes[off[2] + 48 + 30] ^= 0x10;
  WriteBytes(file(1), bytes);
  SessionReader reader(path());
  ExpectFrames(reader, 1, {0, 1, 3, 4, 5});
  ASSERT_EQ(reader.damage().size(), 1u);
  EXPECT_EQ(reader.damage()[0].offset, off[2]);
  EXPECT_NE(reader.damage()[0].what.find("record seq 2: payload checksum mismatch"), std::string::npos)
      << reader.damage()[0].what;
}

TEST_F(SessionDamage, FlippedHeaderByteResynchronisesOnTheNextRecord) {
  const std::vector<uint64_t>& off = offsets_[1];
  // A byte of the seq, of the payload size, and of the magic: each breaks the header of record 2.
  for (uint64_t at : {off[2] + 9, off[2] + 37, off[2] + 1}) {
    SCOPED_TRACE("flip at " + std::to_string(at - off[2]));
    std::vector<uint8_t> bytes = original_;
    bytes[at] ^= 0x01;
    WriteBytes(file(1), bytes);
    SessionReader reader(path());
    ExpectFrames(reader, 1, {0, 1, 3, 4, 5});
    ASSERT_EQ(reader.damage().size(), 1u);
    const Damage& d = reader.damage()[0];
    EXPECT_EQ(d.offset, off[2]);
    EXPECT_NE(d.what.find("corrupt data"), std::string::npos) << d.what;
    EXPECT_NE(d.what.find("skipped " + std::to_string(off[3] - off[2]) + " bytes to the next valid record at offset " +
                          std::to_string(off[3])),
              std::string::npos)
        << d.what;
  }
}

TEST_F(SessionDamage, GarbageToTheEndIsReportedAsSuch) {
  const std::vector<uint64_t>& off = offsets_[1];
  std::vector<uint8_t> bytes = original_;
  for (size_t i = off[3]; i < bytes.size(); ++i) bytes[i] = 0;  // what a power cut can leave
  WriteBytes(file(1), bytes);
  SessionReader reader(path());
  ExpectFrames(reader, 1, {0, 1, 2});
  ASSERT_EQ(reader.damage().size(), 1u);
  EXPECT_EQ(reader.damage()[0].offset, off[3]);
  EXPECT_NE(reader.damage()[0].what.find("to the end of the file"), std::string::npos) << reader.damage()[0].what;
}

TEST_F(SessionDamage, CorruptFileHeaderStillFindsTheRecords) {
  std::vector<uint8_t> bytes = original_;
  bytes[2] ^= 0xff;  // in the magic
  WriteBytes(file(1), bytes);
  SessionReader reader(path());
  ExpectFrames(reader, 1, {0, 1, 2, 3, 4, 5});
  ASSERT_EQ(reader.damage().size(), 1u);
  EXPECT_NE(reader.damage()[0].what.find("bad frame file header"), std::string::npos);
  EXPECT_NE(reader.damage()[0].what.find("records start at offset " + std::to_string(offsets_[1][0])),
            std::string::npos)
      << reader.damage()[0].what;
}

TEST_F(SessionDamage, SeveralProblemsAreEachReported) {
  const std::vector<uint64_t>& off = offsets_[1];
  std::vector<uint8_t> bytes = original_;
  bytes[off[1] + 48 + 5] ^= 0x80;  // payload of seq 1
  bytes[off[3] + 20] ^= 0x80;      // header of seq 3
  bytes.resize(off[5] + 60);       // seq 5 torn
  WriteBytes(file(1), bytes);
  SessionReader reader(path());
  ExpectFrames(reader, 1, {0, 2, 4});
  ASSERT_EQ(reader.damage().size(), 3u);
  EXPECT_EQ(reader.damage()[0].offset, off[1]);
  EXPECT_EQ(reader.damage()[1].offset, off[3]);
  EXPECT_EQ(reader.damage()[2].offset, off[5]);
}

TEST_F(SessionDamage, PayloadCheckedOnReadWhenOpeningSkipsIt) {
  const std::vector<uint64_t>& off = offsets_[1];
  std::vector<uint8_t> bytes = original_;
  bytes[off[2] + 48 + 30] ^= 0x10;
  WriteBytes(file(1), bytes);
  SessionReaderOptions options;
  options.verify_payloads = false;
  SessionReader reader(path(), options);
  EXPECT_EQ(reader.num_frames(1), size_t(kFrames));
  EXPECT_TRUE(reader.damage().empty());  // not read yet
  std::vector<uint64_t> seqs;
  while (auto f = reader.Next())
    if (f->camera == 1) seqs.push_back(f->seq);
  EXPECT_EQ(seqs, (std::vector<uint64_t>{0, 1, 3, 4, 5}));
  ASSERT_EQ(reader.damage().size(), 1u);
  EXPECT_EQ(reader.damage()[0].offset, off[2]);
  const Frame f = reader.ReadFrame(1, 2);
  EXPECT_TRUE(f.flags & kFlagCrcError);
  EXPECT_TRUE(f.gray.empty());
  EXPECT_EQ(reader.damage().size(), 1u);  // reported once
}

}  // namespace
}  // namespace hanimcap::capture
