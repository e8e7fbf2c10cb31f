// The report of `hanimcap calibrate` for a person to judge a calibration by: DIR/index.html, one
// page (styles and charts inline, SVG) that links the coverage map of each camera,
// DIR/<camera>_coverage.png, by a relative path, so that the folder can be moved or sent as a whole.
#pragma once

#include <string>

#include "pipeline/session_calibration.h"

namespace hanimcap::report {

// Writes DIR/index.html and the coverage maps, creating DIR; `rig_file` is where the rig was
// written, as the page names it. A camera without intrinsics (nullopt) is listed as not calibrated,
// and the warnings are shown at the top. Throws std::runtime_error naming the file that cannot be
// written.
void WriteCalibrationReport(const pipeline::SessionCalibration& calibration, const std::string& rig_file,
                            const std::string& dir);

}  // namespace hanimcap::report
