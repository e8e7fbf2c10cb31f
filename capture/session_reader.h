// Opens a recorded session (docs/SESSION_FORMAT.md) as a FrameSource, with random access and an
// account of any damage: a torn last record after a crash, corrupt bytes, undecodable JPEGs.
#pragma once

#include <cstdint>
#include <optional>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include "capture/frame_source.h"
#include "capture/gray_decoder.h"
#include "capture/session_format.h"

namespace hanimcap::capture {

// Something wrong in a frame file, found while opening or reading. Frames before it are readable;
// the reader resynchronises on the next valid record after it where there is one.
struct Damage {
  int camera = 0;
  uint64_t offset = 0;  // byte offset in the camera's frame file where the damage starts
  std::string what;     // one line: what is wrong and what was skipped
};

// A frame whose bytes are as recorded (checksum fine) but do not decode: the camera sent a broken
// JPEG. Next() skips it.
struct DecodeFailure {
  int camera = 0;
  size_t index = 0;  // frame index within the camera
  uint64_t seq = 0;
  std::string what;
};

// One good record: what its header says, and where it is.
struct RecordInfo : RecordHeader {
  uint64_t offset = 0;  // of the record header
};

struct SessionReaderOptions {
  // Read every payload while opening and check its checksum, so that damage() is complete from the
  // start and frame counts exclude corrupt frames. Off: opening reads only the record headers
  // (jumping from one to the next), and a payload is checked when it is read (a mismatch is added
  // to damage() then and the frame gets kFlagCrcError).
  bool verify_payloads = true;
  bool decode = true;  // Next() fills Frame::gray
};

class SessionReader : public FrameSource {
 public:
  // Throws SessionError for a missing folder, a missing or malformed session.json (naming the
  // field), a missing frame file, or a frame file that belongs to another camera.
  explicit SessionReader(const std::string& folder, SessionReaderOptions options = {});
  ~SessionReader() override;
  SessionReader(const SessionReader&) = delete;
  SessionReader& operator=(const SessionReader&) = delete;

  const std::vector<CameraInfo>& cameras() const override { return cameras_; }
  // The frames of all cameras merged by device timestamp (ties: lower camera index first), each
  // camera's in file order. Frames that fail their checksum or do not decode are skipped and
  // reported in damage() / decode_failures().
  std::optional<Frame> Next() override;
  void Rewind();  // Next() starts again from the first frames

  const std::string& folder() const { return folder_; }
  const SessionManifest& manifest() const { return manifest_; }
  int FindCamera(const std::string& name) const;  // -1 when there is none
  std::string file_path(int camera) const;
  uint64_t file_size(int camera) const { return streams_.at(camera).size; }

  size_t num_frames(int camera) const { return streams_.at(camera).records.size(); }
  const std::vector<RecordInfo>& records(int camera) const { return streams_.at(camera).records; }
  // Frame `index` of `camera` (0-based, in file order). Throws std::out_of_range naming the valid
  // range, SessionError when the file cannot be read. A checksum mismatch or decode failure does
  // not throw: the frame comes back with kFlagCrcError / kFlagDecodeError and an empty gray.
  Frame ReadFrame(int camera, size_t index, bool decode = true);

  const std::vector<Damage>& damage() const { return damage_; }
  const std::vector<DecodeFailure>& decode_failures() const { return decode_failures_; }

 private:
  struct Stream {
    int fd = -1;
    uint64_t size = 0;
    std::vector<RecordInfo> records;
    std::vector<bool> payload_checked;  // lazily verified records (verify_payloads off)
    size_t next = 0;                    // Next()'s cursor
  };

  // Reads the camera's frame file: its header, then every record (Stream::records), noting damage.
  void Scan(int camera);
  // Checks the file header against the manifest (throws SessionError for another camera's file);
  // the offset of the first record, or nullopt when there is none to read.
  std::optional<uint64_t> ScanFileHeader(int camera);
  // Takes the record at `pos` into Stream::records when it is whole and intact; the offset to go on
  // from, or nullopt at a torn end or corrupt data up to the end.
  std::optional<uint64_t> ScanRecord(int camera, uint64_t pos, std::vector<uint8_t>* payload);
  // The next valid record after bad header bytes at `pos`, with the damage noted.
  std::optional<uint64_t> SkipCorruptData(int camera, uint64_t pos, RecordHeaderStatus status);
  void AddDamage(int camera, uint64_t offset, std::string what);

  std::string folder_;
  SessionReaderOptions options_;
  SessionManifest manifest_;
  std::vector<CameraInfo> cameras_;
  std::vector<Stream> streams_;
  std::vector<Damage> damage_;
  std::vector<DecodeFailure> decode_failures_;
  std::set<std::pair<int, size_t>> failed_frames_;  // reported once, however often read
  GrayDecoder decoder_;
};

}  // namespace hanimcap::capture
