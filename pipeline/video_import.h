// Recorded videos (one file per camera: a phone's MP4, a webcam's MJPEG AVI) turned into a session,
// as `hanimcap import` runs it, so that they go through detect, calibrate and solve like a capture
// (capture/video_file_source.h): JPEG packets stored unchanged, other codecs as gray JPEG.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "capture/video_file_source.h"
#include "pipeline/observer.h"
#include "util/version.h"

namespace hanimcap::pipeline {

struct VideoImportOptions {
  std::vector<std::string> videos;  // one file per camera
  std::vector<std::string> names;   // per file; empty: cam0, cam1, ...
  std::vector<double> offsets_s;    // per file, added to its timestamps; empty: none
  std::string out;                  // the session folder to create
  std::string created_by = util::CreatedBy("import");
  Observer observer;  // progress ("import")
};

struct ImportedCamera {
  capture::CameraInfo info;
  capture::VideoFileStats stats;  // codec, passed through or re-encoded, frames without a timestamp
  uint64_t frames = 0;            // written
  int64_t first_t_ns = 0, last_t_ns = 0;
  uint64_t bytes = 0;
};

struct VideoImport {
  std::vector<ImportedCamera> cameras;
  int frames = 0;        // over every camera
  int jpeg_quality = 0;  // of the frames re-encoded
};

// Throws OptionError for names or offsets that are not one per file, or names that are empty or
// repeat; what capture::VideoFileSource and capture::SessionWriter throw for a file that cannot be
// read or a session that cannot be created; std::runtime_error when writing fails.
VideoImport ImportVideos(const VideoImportOptions& options);

}  // namespace hanimcap::pipeline
