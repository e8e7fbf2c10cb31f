// Recorded videos (a phone's MP4, a webcam's MJPEG AVI, anything OpenCV's FFmpeg backend reads) as a
// FrameSource: one file per camera, timestamps from the container, so that `hanimcap import` can
// turn them into a session that the rest of the pipeline reads like a capture.
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "capture/frame_source.h"

namespace hanimcap::capture {

struct VideoFile {
  std::string path;
  std::string name;     // the camera's name; empty: "cam<i>" for file i
  double offset_s = 0;  // added to every timestamp of the file: where its first frame is on the
                        // session's time axis (videos started by hand start at different times)
};

struct VideoFileSourceOptions {
  // Frames that are not MJPEG in the file are decoded and stored as baseline gray JPEGs of this
  // quality (sessions hold MJPEG or raw gray). At 95 the re-encoding moves tag corners by hundredths
  // of a pixel, far below the video codec's own loss, at a fraction of raw gray's size
  // (tests/capture/video_file_source_test.cc).
  int jpeg_quality = 95;
  bool decode = true;  // Next() fills Frame::gray (the decoding of Frame::data)

  // Check(): throws std::invalid_argument naming the field for a jpeg_quality outside 1-100.
  void Check() const;
};

// What became of one file.
struct VideoFileStats {
  std::string codec;         // the stream's fourcc as OpenCV reports it, e.g. "MJPG", "avc1"
  bool passthrough = false;  // the file's own JPEG packets are the payloads, byte for byte
  uint64_t frames = 0;       // read from the file so far (Next() reads ahead)
  // Frames the container gave no usable timestamp (OpenCV 4.6 reports 0 ms for the frames a
  // decoder with a reordering delay, e.g. H.264 with B-frames, gives out after the last packet):
  // placed 1/fps after the frame before.
  uint64_t extrapolated = 0;
  double fps_reported = 0;  // CAP_PROP_FPS, before the check against the timestamps
};

class VideoFileSource : public FrameSource {
 public:
  // Opens every file (camera i = file i) and reads its first frames (to check that there are any
  // and that the reported frame rate is the real one). Throws std::runtime_error naming the file
  // for a missing, unreadable or empty file or one without a video stream, saying what to do;
  // std::invalid_argument for options that fail Check().
  explicit VideoFileSource(const std::vector<VideoFile>& files, VideoFileSourceOptions options = {});
  ~VideoFileSource() override;
  VideoFileSource(const VideoFileSource&) = delete;
  VideoFileSource& operator=(const VideoFileSource&) = delete;

  const std::vector<CameraInfo>& cameras() const override { return cameras_; }
  // The frames of all files merged by t_ns (ties: lower camera first), each file's in file order.
  // Frame: seq = index in the file, t_ns = the container's presentation time of the frame (relative
  // to the stream's start, so the first frame is at 0) + the file's offset, host_t_ns = 0 (there
  // is no host clock; ClockAlignment then leaves the camera's t_ns as it is), flags = keyframe.
  std::optional<Frame> Next() override;

  const VideoFileStats& stats(int camera) const;
  // An estimate of each file's frame count from its container (0 when it does not say); for
  // progress displays only: the real count is what Next() delivers.
  uint64_t estimated_frames(int camera) const;

 private:
  struct Stream;
  std::vector<CameraInfo> cameras_;
  std::vector<std::unique_ptr<Stream>> streams_;
  VideoFileSourceOptions options_;
};

}  // namespace hanimcap::capture
