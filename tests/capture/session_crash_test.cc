// A writer killed with SIGKILL mid-recording, or stopped by a full disk, leaves a session that
// opens with every completed frame intact.
#include <signal.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstring>

#include <gtest/gtest.h>

#include "capture/session_reader.h"
#include "capture/session_writer.h"
#include "tests/capture/session_test_util.h"

namespace hanimcap::capture {
namespace {

using namespace capture::testing;

// What the child tells the parent after each Append has returned.
struct Written {
  int32_t camera;
  int32_t ok;
  uint64_t seq;
};

bool ReadFull(int fd, void* buf, size_t n) {
  auto* p = static_cast<uint8_t*>(buf);
  while (n > 0) {
    const ssize_t got = ::read(fd, p, n);
    if (got < 0 && errno == EINTR) continue;
    if (got <= 0) return false;
    p += got;
    n -= size_t(got);
  }
  return true;
}

void WriteFull(int fd, const void* buf, size_t n) {
  const auto* p = static_cast<const uint8_t*>(buf);
  while (n > 0) {
    const ssize_t put = ::write(fd, p, n);
    if (put < 0 && errno == EINTR) continue;
    if (put <= 0) ::_exit(3);
    p += put;
    n -= size_t(put);
  }
}

class SessionCrash : public TempDirTest {};

// Records two cameras (big raw frames, so that a kill often lands inside a write) in a child
// process, kills it after `frames` reported frames, and checks what the session holds.
void KillMidRecording(const fs::path& folder, int frames) {
  const SessionManifest m =
      Manifest({Camera("cam0", 640, 480, PixelFormat::kGray8), Camera("cam1", 320, 240, PixelFormat::kMjpeg)});
  // Frames made beforehand so the child spends its time writing, and for the comparison.
  std::vector<std::vector<Frame>> made(2);
  constexpr int kDistinct = 16;
  for (int c = 0; c < 2; ++c)
    for (int s = 0; s < kDistinct; ++s) made[c].push_back(MakeFrame(c, uint64_t(s), m.cameras[c].info));

  int pipe_fd[2];
  ASSERT_EQ(::pipe(pipe_fd), 0);
  const pid_t child = ::fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    ::close(pipe_fd[0]);
    try {
      SessionWriter writer(folder.string(), m);
      for (uint64_t seq = 0;; ++seq) {
        for (int c = 0; c < 2; ++c) {
          Frame f = made[c][seq % kDistinct];
          f.seq = seq;  // content repeats every kDistinct frames, seq and time do not
          f.t_ns = FrameTime(c, seq);
          const Written w{c, writer.Append(c, f) ? 1 : 0, seq};
          WriteFull(pipe_fd[1], &w, sizeof w);
          if (!w.ok) ::_exit(2);
        }
      }
    } catch (...) {
      ::_exit(4);
    }
  }
  ::close(pipe_fd[1]);
  std::vector<uint64_t> reported(2, 0);
  Written w{};
  int total = 0;
  while (total < frames && ReadFull(pipe_fd[0], &w, sizeof w)) {
    ASSERT_TRUE(w.ok);
    ++reported[w.camera];
    ++total;
  }
  ASSERT_EQ(::kill(child, SIGKILL), 0);
  int status = 0;
  ASSERT_EQ(::waitpid(child, &status, 0), child);
  ASSERT_TRUE(WIFSIGNALED(status) && WTERMSIG(status) == SIGKILL) << "the child ended on its own: " << status;
  while (ReadFull(pipe_fd[0], &w, sizeof w)) ++reported[w.camera];  // reports still in the pipe
  ::close(pipe_fd[0]);

  SessionReader reader(folder.string());
  for (int c = 0; c < 2; ++c) {
    SCOPED_TRACE("camera " + std::to_string(c));
    const size_t n = reader.num_frames(c);
    // Every frame whose Append returned is there; at most the one being written is lost.
    EXPECT_GE(n, reported[c]);
    EXPECT_LE(n, reported[c] + 1);
    for (size_t i = 0; i < n; ++i) {
      const Frame f = reader.ReadFrame(c, i);
      ASSERT_EQ(f.seq, i);
      ASSERT_EQ(f.data, made[c][i % kDistinct].data) << "frame " << i;
      ASSERT_FALSE(f.gray.empty());
    }
  }
  size_t torn = 0;
  for (const Damage& d : reader.damage()) {
    EXPECT_NE(d.what.find("torn last record"), std::string::npos) << d.what;
    ++torn;
  }
  EXPECT_LE(torn, 2u);  // at most one per camera
}

TEST_F(SessionCrash, SigkillLosesAtMostTheFrameBeingWritten) {
  for (int frames : {1, 7, 40, 101, 250}) {
    SCOPED_TRACE(::testing::Message() << "killed after " << frames << " frames");
    KillMidRecording(dir_ / ::testing::PrintToString(frames), frames);
  }
}

// The file size limit stands in for a full disk: the same partial write, then an error (EFBIG
// instead of ENOSPC). In a child, since the limit is per process.
TEST_F(SessionCrash, FileSizeLimitStopsTheWriterAndKeepsWhatWasWritten) {
  const fs::path folder = dir_ / "s";
  const SessionManifest m = Manifest({Camera("cam0", 100, 100, PixelFormat::kGray8)});
  constexpr rlim_t kLimit = 100000;
  int pipe_fd[2];
  ASSERT_EQ(::pipe(pipe_fd), 0);
  const pid_t child = ::fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    ::close(pipe_fd[0]);
    ::signal(SIGXFSZ, SIG_IGN);  // get EFBIG from write(2) instead of being killed
    const rlimit limit{kLimit, kLimit};
    if (::setrlimit(RLIMIT_FSIZE, &limit) != 0) ::_exit(5);
    std::string message;
    uint64_t appended = 0;
    try {
      SessionWriter writer(folder.string(), m);
      for (uint64_t seq = 0; seq < 1000; ++seq) {
        if (!writer.Append(0, MakeFrame(0, seq, m.cameras[0].info))) break;
        ++appended;
      }
      message = writer.error();
      const bool later = writer.Append(0, MakeFrame(0, 0, m.cameras[0].info));
      if (later) message = "Append succeeded after the writer stopped";
      writer.Close();
    } catch (const std::exception& e) {
      message = std::string("exception: ") + e.what();
    }
    WriteFull(pipe_fd[1], &appended, sizeof appended);
    WriteFull(pipe_fd[1], message.data(), message.size());
    ::_exit(0);
  }
  ::close(pipe_fd[1]);
  uint64_t appended = 0;
  ASSERT_TRUE(ReadFull(pipe_fd[0], &appended, sizeof appended));
  std::string message;
  char buf[512];
  for (ssize_t n; (n = ::read(pipe_fd[0], buf, sizeof buf)) > 0;) message.append(buf, size_t(n));
  ::close(pipe_fd[0]);
  int status = 0;
  ASSERT_EQ(::waitpid(child, &status, 0), child);
  ASSERT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << status;

  const uint64_t record = 48 + 100 * 100;
  const uint64_t header = 36 + 4;
  EXPECT_EQ(appended, (kLimit - header) / record);
  EXPECT_NE(message.find((folder / "cam0.frames").string()), std::string::npos) << message;
  EXPECT_NE(message.find(std::strerror(EFBIG)), std::string::npos) << message;
  EXPECT_NE(message.find("everything before is kept"), std::string::npos) << message;

  SessionReader reader(folder.string());
  ASSERT_EQ(reader.num_frames(0), appended);
  for (size_t i = 0; i < appended; ++i) EXPECT_EQ(reader.ReadFrame(0, i).data, MakeFrame(0, i, m.cameras[0].info).data);
  // The writer cut off the part of the record that did get in.
  EXPECT_TRUE(reader.damage().empty());
  EXPECT_EQ(fs::file_size(folder / "cam0.frames"), header + appended * record);
}

}  // namespace
}  // namespace hanimcap::capture
