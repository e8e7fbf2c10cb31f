#include "capture/session_reader.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include "capture/crc32c.h"

namespace hanimcap::capture {
namespace {

namespace fs = std::filesystem;

// pread until n bytes are in; false if the file ends first. Throws on an I/O error.
bool ReadAt(int fd, void* buf, size_t n, uint64_t offset, const std::string& path) {
  auto* p = static_cast<uint8_t*>(buf);
  while (n > 0) {
    const ssize_t got = ::pread(fd, p, n, off_t(offset));
    if (got < 0) {
      if (errno == EINTR) continue;
      throw SessionError("cannot read " + path + " at offset " + std::to_string(offset) + ": " + std::strerror(errno));
    }
    if (got == 0) return false;
    p += got;
    n -= size_t(got);
    offset += uint64_t(got);
  }
  return true;
}

// The first offset >= from where a record header with a valid checksum starts, if any: how the
// scan gets past corrupt bytes. Reads in large chunks that overlap by one header, so a header
// across a chunk boundary is not missed.
std::optional<uint64_t> FindNextRecord(int fd, uint64_t from, uint64_t size, const std::string& path) {
  constexpr size_t kChunk = 1 << 20;
  std::vector<uint8_t> buf(kChunk + kRecordHeaderSize);
  for (uint64_t base = from; base + kRecordHeaderSize <= size; base += kChunk) {
    const size_t n = size_t(std::min<uint64_t>(buf.size(), size - base));
    if (!ReadAt(fd, buf.data(), n, base, path)) return std::nullopt;
    const size_t last = std::min(n - kRecordHeaderSize, kChunk - 1);
    for (size_t i = 0; i <= last; ++i) {
      if (buf[i] != kRecordMagic[0] || std::memcmp(&buf[i], kRecordMagic, 4) != 0) continue;
      RecordHeader h;
      if (DecodeRecordHeader(&buf[i], &h) == RecordHeaderStatus::kOk) return base + i;
    }
  }
  return std::nullopt;
}

std::string Describe(const CameraInfo& c) {
  return "\"" + c.name + "\" " + PixelFormatName(c.format) + " " + std::to_string(c.width) + "x" +
         std::to_string(c.height);
}

}  // namespace

SessionReader::SessionReader(const std::string& folder, SessionReaderOptions options)
    : folder_(folder), options_(options) {
  std::error_code ec;
  if (!fs::exists(folder_, ec)) throw SessionError("session folder " + folder_ + " does not exist");
  if (!fs::is_directory(folder_, ec)) throw SessionError(folder_ + " is not a session folder (not a folder)");
  const std::string manifest_path = folder_ + "/" + kManifestFileName;
  std::ifstream in(manifest_path, std::ios::binary);
  if (!in) {
    throw SessionError(manifest_path + ": " +
                       (fs::exists(manifest_path, ec) ? std::string("cannot read: ") + std::strerror(errno)
                                                      : std::string("missing (not a hanimcap session folder?)")));
  }
  std::stringstream text;
  text << in.rdbuf();
  manifest_ = ParseManifest(text.str(), manifest_path);
  for (const SessionCamera& c : manifest_.cameras) cameras_.push_back(c.info);

  streams_.resize(cameras_.size());
  try {
    for (size_t c = 0; c < cameras_.size(); ++c) {
      const std::string path = file_path(int(c));
      Stream& s = streams_[c];
      s.fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
      if (s.fd < 0) {
        const int err = errno;
        throw SessionError("frame file " + path + " of camera \"" + cameras_[c].name +
                           "\": " + (err == ENOENT ? std::string("missing") : std::strerror(err)));
      }
      struct stat st {};
      if (::fstat(s.fd, &st) != 0) throw SessionError("cannot stat " + path + ": " + std::strerror(errno));
      s.size = uint64_t(st.st_size);
      Scan(int(c));
    }
  } catch (...) {
    for (Stream& s : streams_)
      if (s.fd >= 0) ::close(s.fd);
    throw;
  }
}

SessionReader::~SessionReader() {
  for (Stream& s : streams_)
    if (s.fd >= 0) ::close(s.fd);
}

std::string SessionReader::file_path(int camera) const { return folder_ + "/" + manifest_.cameras.at(camera).file; }

int SessionReader::FindCamera(const std::string& name) const {
  for (size_t c = 0; c < cameras_.size(); ++c)
    if (cameras_[c].name == name) return int(c);
  return -1;
}

void SessionReader::AddDamage(int camera, uint64_t offset, std::string what) {
  damage_.push_back({camera, offset, std::move(what)});
}

// Walks the file record by record, jumping over payloads by their sizes. Every header is checked;
// a bad one sends the scan looking for the next valid header, and each problem is reported once
// with what it cost.
void SessionReader::Scan(int camera) {
  Stream& s = streams_[camera];
  std::optional<uint64_t> pos = ScanFileHeader(camera);
  if (!pos) return;
  std::vector<uint8_t> payload;
  while (*pos < s.size) {
    pos = ScanRecord(camera, *pos, &payload);
    if (!pos) break;
  }
  s.payload_checked.assign(s.records.size(), options_.verify_payloads);
}

std::optional<uint64_t> SessionReader::ScanFileHeader(int camera) {
  Stream& s = streams_[camera];
  const std::string path = file_path(camera);
  const CameraInfo& info = cameras_[camera];

  std::vector<uint8_t> head(std::min<uint64_t>(s.size, kFileHeaderFixedSize + kMaxCameraNameSize + 4));
  ReadAt(s.fd, head.data(), head.size(), 0, path);
  FrameFileHeader fh;
  size_t header_size = 0;
  std::string error;
  if (s.size == 0) {
    AddDamage(camera, 0, "empty frame file: no header, no frames (the writer stopped before writing any)");
    return std::nullopt;
  }
  if (DecodeFileHeader(head.data(), head.size(), &fh, &header_size, &error)) {
    if (fh.camera_name != info.name || fh.format != info.format || fh.width != uint32_t(info.width) ||
        fh.height != uint32_t(info.height)) {
      CameraInfo other = info;
      other.name = fh.camera_name;
      other.format = fh.format;
      other.width = int(fh.width);
      other.height = int(fh.height);
      throw SessionError(path + ": this frame file is camera " + Describe(other) + " but " + kManifestFileName +
                         " says " + Describe(info));
    }
    return header_size;
  }
  const auto next = FindNextRecord(s.fd, 0, s.size, path);
  AddDamage(camera, 0,
            "bad frame file header (" + error + "); " +
                (next ? "records start at offset " + std::to_string(*next) : std::string("no valid record found")));
  return next;
}

std::optional<uint64_t> SessionReader::ScanRecord(int camera, uint64_t pos, std::vector<uint8_t>* payload) {
  Stream& s = streams_[camera];
  const std::string path = file_path(camera);
  const uint64_t left = s.size - pos;
  if (left < kRecordHeaderSize) {
    AddDamage(camera, pos,
              "torn last record: " + std::to_string(left) + " of " + std::to_string(kRecordHeaderSize) +
                  " header bytes at the end of the file (the writer stopped while writing it)");
    return std::nullopt;
  }
  uint8_t hb[kRecordHeaderSize];
  ReadAt(s.fd, hb, kRecordHeaderSize, pos, path);
  RecordHeader h;
  const RecordHeaderStatus status = DecodeRecordHeader(hb, &h);
  if (status != RecordHeaderStatus::kOk) return SkipCorruptData(camera, pos, status);
  const uint64_t end = pos + kRecordHeaderSize + h.payload_size;
  if (end > s.size) {
    AddDamage(camera, pos,
              "torn last record (seq " + std::to_string(h.seq) + "): payload has " +
                  std::to_string(left - kRecordHeaderSize) + " of " + std::to_string(h.payload_size) +
                  " bytes (the writer stopped while writing it)");
    return std::nullopt;
  }
  if (options_.verify_payloads) {
    payload->resize(h.payload_size);
    ReadAt(s.fd, payload->data(), payload->size(), pos + kRecordHeaderSize, path);
    if (Crc32c(payload->data(), payload->size()) != h.payload_crc) {
      AddDamage(camera, pos, "record seq " + std::to_string(h.seq) + ": payload checksum mismatch; frame skipped");
      return end;
    }
  }
  RecordInfo record;
  static_cast<RecordHeader&>(record) = h;
  record.offset = pos;
  s.records.push_back(record);
  return end;
}

std::optional<uint64_t> SessionReader::SkipCorruptData(int camera, uint64_t pos, RecordHeaderStatus status) {
  const Stream& s = streams_[camera];
  const auto next = FindNextRecord(s.fd, pos + 1, s.size, file_path(camera));
  if (next) {
    AddDamage(camera, pos,
              std::string("corrupt data (") + RecordHeaderStatusText(status) + "): skipped " +
                  std::to_string(*next - pos) + " bytes to the next valid record at offset " + std::to_string(*next));
    return next;
  }
  AddDamage(camera, pos,
            std::string("corrupt data (") + RecordHeaderStatusText(status) + ") from here to the end of the file (" +
                std::to_string(s.size - pos) + " bytes); no valid record after it");
  return std::nullopt;
}

Frame SessionReader::ReadFrame(int camera, size_t index, bool decode) {
  if (camera < 0 || camera >= int(streams_.size()))
    throw std::out_of_range("no camera " + std::to_string(camera) + " (the session has " +
                            std::to_string(streams_.size()) + ")");
  Stream& s = streams_[camera];
  if (index >= s.records.size())
    throw std::out_of_range("camera " + cameras_[camera].name + " has " + std::to_string(s.records.size()) + " frames" +
                            (s.records.empty() ? std::string() : " (0-" + std::to_string(s.records.size() - 1) + ")") +
                            "; there is no frame " + std::to_string(index));
  const RecordInfo& r = s.records[index];
  Frame f;
  f.camera = camera;
  f.seq = r.seq;
  f.t_ns = r.t_ns;
  f.host_t_ns = r.host_t_ns;
  f.flags = r.flags;
  f.data.resize(r.payload_size);
  const std::string path = file_path(camera);
  if (!ReadAt(s.fd, f.data.data(), f.data.size(), r.offset + kRecordHeaderSize, path))
    throw SessionError(path + ": file shrank while open (frame " + std::to_string(index) + ")");
  const bool first_report = failed_frames_.count({camera, index}) == 0;
  if (!s.payload_checked[index]) {
    if (Crc32c(f.data.data(), f.data.size()) != r.payload_crc) {
      f.flags |= kFlagCrcError;
      if (first_report) {
        failed_frames_.insert({camera, index});
        AddDamage(camera, r.offset,
                  "record seq " + std::to_string(r.seq) + ": payload checksum mismatch; frame skipped");
      }
      return f;
    }
    s.payload_checked[index] = true;
  }
  if (decode) {
    std::string error;
    if (!decoder_.Decode(f.data.data(), f.data.size(), cameras_[camera].format, cameras_[camera].width,
                         cameras_[camera].height, &f.gray, &error)) {
      f.flags |= kFlagDecodeError;
      if (first_report) {
        failed_frames_.insert({camera, index});
        decode_failures_.push_back({camera, index, r.seq, error});
      }
    }
  }
  return f;
}

std::optional<Frame> SessionReader::Next() {
  for (;;) {
    int best = -1;
    for (size_t c = 0; c < streams_.size(); ++c) {
      const Stream& s = streams_[c];
      if (s.next >= s.records.size()) continue;
      if (best < 0 || s.records[s.next].t_ns < streams_[best].records[streams_[best].next].t_ns) best = int(c);
    }
    if (best < 0) return std::nullopt;
    Frame f = ReadFrame(best, streams_[best].next++, options_.decode);
    if (f.flags & (kFlagCrcError | kFlagDecodeError)) continue;
    return f;
  }
}

void SessionReader::Rewind() {
  for (Stream& s : streams_) s.next = 0;
}

}  // namespace hanimcap::capture
