// The on-disk layout of a recorded session (docs/SESSION_FORMAT.md): the session.json manifest,
// the frame file header, and the fixed little-endian record header. Encoding and decoding only;
// SessionWriter and SessionReader do the I/O.
#pragma once

#include <cstddef>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

#include "capture/frame_source.h"

namespace hanimcap::capture {

// A session that cannot be opened or created: missing folder or file, malformed manifest. The
// message names the file and, for the manifest, the field.
struct SessionError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// ---- session.json -------------------------------------------------------------------------

inline constexpr char kManifestFileName[] = "session.json";
inline constexpr char kSessionFormatName[] = "hanimcap-session";
inline constexpr int kSessionVersion = 1;

struct SessionCamera {
  CameraInfo info;
  std::string file;  // the frame file, a plain file name inside the session folder
};

struct SessionManifest {
  int version = kSessionVersion;
  std::string created_by;  // what produced it, e.g. "hanimcap 0.1.0 render" (util::CreatedBy)
  std::string created;     // UTC, ISO 8601 ("2024-12-14T21:20:00Z")
  std::vector<SessionCamera> cameras;
  std::string rig;  // optional, relative paths; empty when absent
  std::string markers;
  std::string truth;  // synthetic sessions: the ground-truth folder, e.g. "truth/"
};

std::string ManifestToJson(const SessionManifest& manifest);
// Throws SessionError "SOURCE: FIELD: problem" for anything malformed or missing. Unknown fields
// are ignored so that later versions can add some.
SessionManifest ParseManifest(const std::string& text, const std::string& source);
// A name that may stand in a manifest as a file of the session: no folders, nothing hidden.
bool IsPlainFileName(const std::string& name);

// ---- frame files ------------------------------------------------------------------------------
//
// A frame file is its header followed by records, appended one after the other:
//   header: "HCFRAMES" u32 version, u32 header_size, u32 fourcc, u32 width, u32 height,
//           u32 name_size, name bytes, u32 CRC-32C of all the preceding header bytes
//   record: RecordHeader (kRecordHeaderSize bytes) then payload_size payload bytes

inline constexpr char kFrameFileMagic[8] = {'H', 'C', 'F', 'R', 'A', 'M', 'E', 'S'};
inline constexpr uint32_t kFrameFileVersion = 1;
inline constexpr size_t kFileHeaderFixedSize = 32;  // the fields before the name
inline constexpr size_t kMaxCameraNameSize = 1024;

struct FrameFileHeader {
  uint32_t version = kFrameFileVersion;
  PixelFormat format = PixelFormat::kMjpeg;
  uint32_t width = 0;
  uint32_t height = 0;
  std::string camera_name;
};

std::vector<uint8_t> EncodeFileHeader(const FrameFileHeader& header);
// Decodes the header at the start of `data`. On success stores it and its size in bytes; on
// failure returns false and says why in *error ("bad magic", "header checksum mismatch", ...).
bool DecodeFileHeader(const uint8_t* data, size_t size, FrameFileHeader* header, size_t* header_size,
                      std::string* error);

// Record header, all little-endian:
//   0 u32 magic "HREC"   4 u32 header_size (48)   8 u64 seq   16 i64 t_ns   24 i64 host_t_ns
//   32 u32 flags   36 u32 payload_size   40 u32 payload CRC-32C   44 u32 CRC-32C of bytes 0-43
// The magic lets a reader find the next record after damage; the header CRC makes a false match
// (payload bytes that happen to look like a header) a 1 in 2^32 event on top of the magic.
inline constexpr uint8_t kRecordMagic[4] = {'H', 'R', 'E', 'C'};
inline constexpr size_t kRecordHeaderSize = 48;
// A sanity bound, far above any real frame (a 4096x4096 gray frame is 16 MiB).
inline constexpr uint32_t kMaxPayloadSize = 256u << 20;

struct RecordHeader {
  uint64_t seq = 0;
  int64_t t_ns = 0;
  int64_t host_t_ns = 0;
  uint32_t flags = 0;
  uint32_t payload_size = 0;
  uint32_t payload_crc = 0;
};

enum class RecordHeaderStatus { kOk, kBadMagic, kBadSize, kBadChecksum, kPayloadTooLarge };
const char* RecordHeaderStatusText(RecordHeaderStatus status);

// Writes kRecordHeaderSize bytes, computing the header checksum.
void EncodeRecordHeader(const RecordHeader& header, uint8_t* out);
// Reads kRecordHeaderSize bytes; *header is filled only when the result is kOk.
RecordHeaderStatus DecodeRecordHeader(const uint8_t* in, RecordHeader* header);

}  // namespace hanimcap::capture
