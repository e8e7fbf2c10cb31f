// hanimcap bench record: what recording costs. Fake UVC cameras on the real clock deliver MJPEG
// frames at their rate (the frames of a recorded session, or the fake's test pattern) while
// RecordSession writes them to disk exactly as `hanimcap record` does; measured per camera: frames,
// drops the fake driver made for want of a buffer (ours: we were too slow), CPU time per frame on
// the record path. The peer, in the same run: what a recorder built on OpenCV spends per frame on
// the same JPEGs (cv::imdecode, as VideoCapture hands out decoded images, then cv::VideoWriter's
// MJPEG encoder), the usual way to record webcams.
#pragma once

#include <string>
#include <vector>

#include "pipeline/observer.h"

namespace hanimcap::bench {

struct RecordBenchOptions {
  int cameras = 4;
  int width = 1280;
  int height = 720;
  double fps = 30;
  double seconds = 10;
  // fake:... content per camera: "pattern" or a session camera "SESSION@CAMERA" (cycled over the
  // session's cameras for more cameras than it has).
  std::string content = "pattern";
  std::string work;             // where the session is written (default: a temporary folder, removed)
  int peer_frames = 60;         // frames the OpenCV peer encodes
  pipeline::Observer observer;  // the recording's status line
};

struct RecordBenchResult {
  std::string method;  // "hanimcap-record" or "opencv-decode-encode"
  int cameras = 0;
  int width = 0, height = 0;
  double fps = 0;
  double seconds = 0;
  long long frames = 0;
  long long dropped_by_us = 0;         // the fake driver found no free buffer
  long long dropped_seen = 0;          // sequence gaps we counted (equal when nothing else dropped)
  double cpu_ms_per_frame = 0;         // the capture threads' CPU time, less the fake driver's
  double system_ms_per_frame = 0;      // of cpu_ms_per_frame, in the kernel (write, poll)
  double driver_cpu_ms_per_frame = 0;  // the fake driver's, which ran on those threads
  double jpeg_kb = 0;                  // mean frame size
  double mb_per_s = 0;                 // written
};

std::vector<RecordBenchResult> RunRecordBench(const RecordBenchOptions& options);
std::string RecordResultJson(const RecordBenchResult& r);
std::string RecordResultTable(const std::vector<RecordBenchResult>& results);

}  // namespace hanimcap::bench
