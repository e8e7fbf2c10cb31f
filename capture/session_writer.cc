#include "capture/session_writer.h"

#include <fcntl.h>
#include <sys/uio.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <stdexcept>

#include "capture/crc32c.h"

namespace hanimcap::capture {
namespace {

namespace fs = std::filesystem;

int64_t MonotonicNs() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return int64_t(ts.tv_sec) * 1000000000 + ts.tv_nsec;
}

std::string UtcNow() {
  const std::time_t now = std::time(nullptr);
  std::tm tm{};
  gmtime_r(&now, &tm);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", &tm);
  return buf;
}

std::string SystemError(int err) { return std::strerror(err); }

// write(2) until everything is out: regular files may take less than asked (signals, size
// limits). Returns 0, or the errno of the failure.
int WriteAll(int fd, iovec* iov, int count) {
  while (count > 0) {
    const ssize_t n = ::writev(fd, iov, count);
    if (n < 0) {
      if (errno == EINTR) continue;
      return errno;
    }
    if (n == 0) return EIO;  // a regular file that accepts nothing and reports nothing
    size_t left = size_t(n);
    while (count > 0 && left >= iov->iov_len) {
      left -= iov->iov_len;
      ++iov;
      --count;
    }
    if (count > 0) {
      iov->iov_base = static_cast<uint8_t*>(iov->iov_base) + left;
      iov->iov_len -= left;
    }
  }
  return 0;
}

// Makes the folder's entries (new files, a rename) durable, not only the files' contents.
void SyncFolder(const std::string& folder) {
  const int fd = ::open(folder.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (fd < 0) return;
  ::fsync(fd);
  ::close(fd);
}

// session.json goes through a temporary file and a rename, so a reader sees either no manifest or
// a complete one, never half of one.
void WriteManifest(const std::string& folder, const std::string& text) {
  const std::string path = folder + "/" + kManifestFileName;
  const std::string tmp = path + ".tmp";
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) throw SessionError("cannot create " + tmp + ": " + SystemError(errno));
  iovec iov{const_cast<char*>(text.data()), text.size()};
  int err = WriteAll(fd, &iov, 1);
  if (err == 0 && ::fdatasync(fd) != 0) err = errno;
  if (::close(fd) != 0 && err == 0) err = errno;
  if (err == 0 && ::rename(tmp.c_str(), path.c_str()) != 0) err = errno;
  if (err != 0) {
    ::unlink(tmp.c_str());
    throw SessionError("cannot write " + path + ": " + SystemError(err));
  }
}

void CheckCameras(SessionManifest& m, const std::string& folder) {
  if (m.cameras.empty()) throw SessionError(folder + ": a session needs at least one camera");
  for (size_t i = 0; i < m.cameras.size(); ++i) {
    SessionCamera& c = m.cameras[i];
    const std::string what = folder + ": camera " + std::to_string(i) + " (\"" + c.info.name + "\"): ";
    if (c.info.name.empty() || c.info.name.size() > kMaxCameraNameSize) throw SessionError(what + "bad name");
    if (c.info.width <= 0 || c.info.height <= 0) throw SessionError(what + "width and height must be positive");
    if (!(c.info.fps > 0)) throw SessionError(what + "fps must be positive");
    if (c.file.empty()) {
      c.file = c.info.name + ".frames";
      const bool plain = c.info.name.find_first_not_of(
                             "abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789_-") == std::string::npos;
      if (!plain) c.file = "cam" + std::to_string(i) + ".frames";
    }
    if (!IsPlainFileName(c.file) || c.file == kManifestFileName)
      throw SessionError(what + "\"" + c.file + "\" cannot be a frame file name");
    for (size_t k = 0; k < i; ++k) {
      if (m.cameras[k].info.name == c.info.name) throw SessionError(what + "duplicate camera name");
      if (m.cameras[k].file == c.file) throw SessionError(what + "frame file " + c.file + " used twice");
    }
  }
}

}  // namespace

SessionWriter::SessionWriter(const std::string& folder, SessionManifest manifest, SessionWriterOptions options)
    : folder_(folder), manifest_(std::move(manifest)), options_(options) {
  CheckCameras(manifest_, folder_);
  if (manifest_.created.empty()) manifest_.created = UtcNow();
  if (manifest_.created_by.empty()) manifest_.created_by = "hanimcap";
  manifest_.version = kSessionVersion;

  std::error_code ec;
  fs::create_directories(folder_, ec);
  if (ec) throw SessionError("cannot create session folder " + folder_ + ": " + ec.message());
  if (fs::exists(fs::path(folder_) / kManifestFileName, ec))
    throw SessionError(folder_ + " already holds a session (" + kManifestFileName + "); not overwriting it");

  // Undo what this constructor made if a later step fails, so that a retry is not blocked.
  auto cleanup = [this] {
    for (auto& s : streams_) {
      if (s->fd >= 0) ::close(s->fd);
      ::unlink(s->path.c_str());
    }
    streams_.clear();
  };
  for (const SessionCamera& c : manifest_.cameras) {
    auto s = std::make_unique<Stream>();
    s->path = folder_ + "/" + c.file;
    // O_EXCL: never append to (or truncate) a file this writer did not create.
    s->fd = ::open(s->path.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_APPEND | O_CLOEXEC, 0644);
    if (s->fd < 0) {
      const int err = errno;
      cleanup();
      throw SessionError("cannot create " + s->path + ": " + SystemError(err));
    }
    FrameFileHeader header;
    header.format = c.info.format;
    header.width = uint32_t(c.info.width);
    header.height = uint32_t(c.info.height);
    header.camera_name = c.info.name;
    std::vector<uint8_t> bytes = EncodeFileHeader(header);
    iovec iov{bytes.data(), bytes.size()};
    streams_.push_back(std::move(s));
    Stream& added = *streams_.back();
    if (const int err = WriteAll(added.fd, &iov, 1); err != 0) {
      cleanup();
      throw SessionError("cannot write " + added.path + ": " + SystemError(err));
    }
    added.size = bytes.size();
    added.last_sync_ns = MonotonicNs();
  }
  try {
    WriteManifest(folder_, ManifestToJson(manifest_));
  } catch (...) {
    cleanup();
    throw;
  }
  SyncFolder(folder_);
}

SessionWriter::~SessionWriter() { Close(); }

std::string SessionWriter::error() const {
  std::lock_guard lock(error_mutex_);
  return error_;
}

uint64_t SessionWriter::frames_written(int camera) const {
  if (camera < 0 || camera >= int(streams_.size())) throw std::out_of_range("no camera " + std::to_string(camera));
  std::lock_guard lock(streams_[camera]->mutex);
  return streams_[camera]->frames;
}

void SessionWriter::Stop(const std::string& message) {
  std::lock_guard lock(error_mutex_);
  if (error_.empty()) error_ = message;  // the first failure is the cause; later ones follow from it
  failed_ = true;
}

bool SessionWriter::Sync(Stream& s, int64_t now_ns) {
  s.last_sync_ns = now_ns;
  if (::fdatasync(s.fd) == 0) return true;
  Stop("cannot sync " + s.path + ": " + SystemError(errno) + "; recording stopped");
  return false;
}

bool SessionWriter::Append(int camera, const Frame& frame) {
  if (camera < 0 || camera >= int(streams_.size()))
    throw std::invalid_argument("SessionWriter::Append: no camera " + std::to_string(camera));
  const CameraInfo& info = manifest_.cameras[camera].info;
  if (info.format == PixelFormat::kGray8 && frame.data.size() != size_t(info.width) * size_t(info.height))
    throw std::invalid_argument("SessionWriter::Append: " + info.name + " is GREY " + std::to_string(info.width) + "x" +
                                std::to_string(info.height) + " but the frame has " +
                                std::to_string(frame.data.size()) + " bytes");
  if (frame.data.size() > kMaxPayloadSize)
    throw std::invalid_argument("SessionWriter::Append: frame of " + std::to_string(frame.data.size()) +
                                " bytes is larger than the format allows");
  if (failed_ || closed_) return false;

  Stream& s = *streams_[camera];
  std::lock_guard lock(s.mutex);
  if (s.fd < 0) return false;
  RecordHeader h;
  h.seq = frame.seq;
  h.t_ns = frame.t_ns;
  h.host_t_ns = frame.host_t_ns;
  h.flags = frame.flags & kRecordedFlagsMask;
  h.payload_size = uint32_t(frame.data.size());
  h.payload_crc = Crc32c(frame.data.data(), frame.data.size());
  uint8_t header[kRecordHeaderSize];
  EncodeRecordHeader(h, header);
  // One writev per record: header and payload reach the file together, no user-space buffer.
  iovec iov[2] = {{header, kRecordHeaderSize}, {const_cast<uint8_t*>(frame.data.data()), frame.data.size()}};
  if (const int err = WriteAll(s.fd, iov, frame.data.empty() ? 1 : 2); err != 0) {
    // Cut off whatever part of this record got in; if that fails too, readers report it as a
    // torn last record, and the records before it are still fine.
    if (::ftruncate(s.fd, off_t(s.size)) != 0) { /* nothing more to do */
    }
    Stop("cannot write " + s.path + ": " + SystemError(err) + "; recording stopped after " + std::to_string(s.frames) +
         " frame(s) of " + info.name + ", everything before is kept");
    return false;
  }
  s.size += kRecordHeaderSize + frame.data.size();
  ++s.frames;
  const int64_t now = MonotonicNs();
  if (double(now - s.last_sync_ns) * 1e-9 >= options_.sync_interval_s && !Sync(s, now)) return false;
  return true;
}

bool SessionWriter::Close() {
  if (closed_.exchange(true)) return ok();
  for (auto& sp : streams_) {
    Stream& s = *sp;
    std::lock_guard lock(s.mutex);
    if (s.fd < 0) continue;
    Sync(s, MonotonicNs());  // after a failure too: what did get written should reach the disk
    if (::close(s.fd) != 0) Stop("cannot close " + s.path + ": " + SystemError(errno));
    s.fd = -1;
  }
  return ok();
}

}  // namespace hanimcap::capture
