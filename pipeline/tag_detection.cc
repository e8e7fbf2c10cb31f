#include "pipeline/tag_detection.h"

#include <filesystem>

#include "capture/apriltag_family.h"
#include "capture/session_reader.h"
#include "pipeline/option_error.h"
#include "util/text_file.h"

namespace hanimcap::pipeline {

TagDetection DetectSessionTagsToFile(const std::string& session, const TagDetectionOptions& options) {
  if (!capture::IsDetectableFamily(options.family))
    throw OptionError("family",
                      "--family " + options.family + ": not a family hanimcap detects (tag36h11, tagStandard41h12)");
  capture::SessionReaderOptions reader_options;
  reader_options.decode = false;  // the pipeline's workers decode, one per camera
  capture::SessionReader reader(session, reader_options);
  TagDetection out;
  out.out = options.out.empty() ? (std::filesystem::path(session) / "tags.jsonl").string() : options.out;
  out.cameras = reader.cameras();
  if (options.on_open) options.on_open(out.cameras);

  capture::DetectPipelineOptions detect;
  detect.tracker.tracking = options.tracking;
  detect.tracker.detector.family = options.family;
  detect.keep_gray = options.keep_gray;
  util::WriteFileAtomically(out.out, [&](std::ostream& file) {
    out.stats = capture::DetectSession(
        reader, detect,
        [&](const capture::FrameDetections& d, const capture::Frame& frame) {
          file << capture::DetectionsToJsonLine(d, out.cameras[d.camera].name) << '\n';
          if (options.on_frame) options.on_frame(d, frame);
        },
        [&](int done, int total) { options.observer.Progress("detect", done, total); });
  });
  options.observer.End("detect");
  out.damaged_places = reader.damage().size();
  return out;
}

}  // namespace hanimcap::pipeline
