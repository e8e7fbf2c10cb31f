// What every rendered session writes alike (RenderSession, RenderBoardSession): the manifest and
// frame files, truth/render.json, the lines of truth/tags.jsonl, and each image as the sensor
// exposes it and the camera encodes it. One place, so that both sessions read the same way.
#pragma once

#include <array>
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "calib/rig.h"
#include "capture/session_writer.h"
#include "synth/frame_timing.h"
#include "synth/session_render.h"

namespace hanimcap::synth {

// Throws capture::SessionError when `folder` holds a session already: before a render's setup,
// which takes a while, as the writer would refuse the folder only after it.
void CheckNewSession(const std::string& folder);

// Starts the session: session.json and the frame files (cameras from the rig, `options.created_by`,
// a fixed date so that same-seed sessions are identical, rig.yaml, truth/, and `markers` unless
// empty), SESSION/rig.yaml and truth/rig.yaml.
std::unique_ptr<capture::SessionWriter> OpenRenderedSession(const std::string& folder, const calib::Rig& rig,
                                                            const SessionRenderOptions& options,
                                                            const std::string& markers);

// truth/render.json: the settings, and each camera's clock offset.
void WriteRenderJson(const std::string& path, const SessionRenderOptions& options,
                     const std::vector<CameraTimeline>& timelines, const calib::Rig& rig);

struct TagLineEntry {
  std::string family;
  int id = 0;
  std::array<Eigen::Vector2d, 4> corners;
  double visibility = 0;
};

// One line of truth/tags.jsonl (docs/SYNTH.md), without the newline.
std::string TagsLine(const std::string& camera, int seq, const FrameTiming& timing,
                     const std::vector<TagLineEntry>& tags);

// Exposes camera `camera`'s `radiance` of frame `seq` (noise drawn from the seed, camera and
// frame), encodes it as the options say and appends it. `gray` is scratch space. Throws
// capture::SessionError when the writer fails.
void WriteImage(capture::SessionWriter* writer, const calib::RigCamera& rig_camera, int camera, int seq,
                const FrameTiming& timing, const std::vector<float>& radiance, const SessionRenderOptions& options,
                std::vector<uint8_t>* gray);

// Throws capture::SessionError when the file cannot be written.
void WriteTextFile(const std::string& path, const std::string& text);

}  // namespace hanimcap::synth
