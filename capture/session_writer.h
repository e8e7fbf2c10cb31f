// Records frames into a new session folder (docs/SESSION_FORMAT.md) so that a crash, kill -9 or a
// full disk loses at most the frame being written.
#pragma once

#include <atomic>
#include <cstdint>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "capture/frame.h"
#include "capture/session_format.h"

namespace hanimcap::capture {

struct SessionWriterOptions {
  // How often each frame file is fdatasync'ed. Every record is handed to the kernel as soon as it
  // is appended (that survives a killed process); the sync bounds what a power cut can take.
  double sync_interval_s = 1.0;
};

class SessionWriter {
 public:
  // Creates FOLDER (and missing parents) and in it one frame file per camera of `manifest` and
  // session.json, so that the session opens from the first moment. Fills in `created` (now) when
  // empty and each camera's `file` ("<name>.frames", or "cam<i>.frames" for names that are not
  // plain file names) when empty. Throws SessionError if FOLDER already holds a session or
  // anything cannot be created (naming the file and the system's reason).
  SessionWriter(const std::string& folder, SessionManifest manifest, SessionWriterOptions options = {});
  ~SessionWriter();  // Close()
  SessionWriter(const SessionWriter&) = delete;
  SessionWriter& operator=(const SessionWriter&) = delete;

  // Appends one record to camera's frame file: frame.data (which must be width*height bytes for a
  // GREY camera), seq, t_ns, host_t_ns and the recorded flag bits; frame.camera and frame.gray are
  // not used. Returns true when the record is in the kernel's hands. Returns false once writing
  // has failed (disk full, I/O error, file size limit): the writer then stops for every camera,
  // error() names the file and the reason, and everything appended before stays readable (a
  // partly written record is cut off again where possible). Throws std::invalid_argument for a
  // bad camera index or payload. Calls for different cameras may run concurrently.
  [[nodiscard]] bool Append(int camera, const Frame& frame);

  // Syncs and closes every frame file. Returns ok(). Further Append calls return false.
  bool Close();

  bool ok() const { return !failed_; }
  std::string error() const;
  const std::string& folder() const { return folder_; }
  const SessionManifest& manifest() const { return manifest_; }
  uint64_t frames_written(int camera) const;

 private:
  struct Stream {
    std::mutex mutex;
    int fd = -1;
    std::string path;
    uint64_t size = 0;  // bytes in the file, to cut off a partly written record
    uint64_t frames = 0;
    int64_t last_sync_ns = 0;
  };

  void Stop(const std::string& message);
  bool Sync(Stream& s, int64_t now_ns);

  std::string folder_;
  SessionManifest manifest_;
  SessionWriterOptions options_;
  std::vector<std::unique_ptr<Stream>> streams_;
  std::atomic<bool> failed_{false};
  std::atomic<bool> closed_{false};
  mutable std::mutex error_mutex_;
  std::string error_;
};

}  // namespace hanimcap::capture
