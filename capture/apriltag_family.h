// apriltag 3.3's tag families by name: the one list of the families hanimcap knows, for the
// detector, the code check, the renderer and the board printer.
#pragma once

#include <memory>
#include <string>

struct apriltag_family;

namespace hanimcap::capture {

using ApriltagFamilyPtr = std::unique_ptr<apriltag_family, void (*)(apriltag_family*)>;

// Every family apriltag 3.3 ships as a square tag: tag16h5 ... tagStandard52h13.
bool IsApriltagFamily(const std::string& name);
const std::string& ApriltagFamilyNames();  // "tag16h5, tag25h9, ...", for messages

// The families hanimcap detects (and prints boards in): tag36h11, the default, which OpenCV and
// Kalibr read too, and tagStandard41h12. The corner refinement is validated on these two only.
bool IsDetectableFamily(const std::string& name);
const std::string& DetectableFamilyNames();  // "tag36h11, tagStandard41h12"

// A new family object the caller owns (empty for an unknown name). A detector needs its own:
// apriltag_detector_add_family stores its decode table inside the family.
ApriltagFamilyPtr CreateApriltagFamily(const std::string& name);

// One read-only family object per name for the program's life, made on first use (thread-safe):
// for codes, cell layout and tag images. Throws std::invalid_argument naming the known families.
const apriltag_family& SharedApriltagFamily(const std::string& name);

}  // namespace hanimcap::capture
