// The render options' Check(): a value that cannot be rendered (no frame rate, no frames, no
// samples per pixel, moves that never end) is refused with its field named, before a session
// folder is written.
#include <filesystem>
#include <stdexcept>

#include <gtest/gtest.h>

#include "calib/board.h"
#include "calib/example_rigs.h"
#include "hanim/builtin_motions.h"
#include "synth/board_motion.h"
#include "synth/board_render.h"
#include "synth/session_render.h"
#include "tests/option_check_util.h"
#include "tests/synth/synth_test_util.h"

namespace hanimcap {
namespace {

using test_util::CheckMessage;
using test_util::CheckMessageWith;

synth::SessionRenderOptions OneFrame() {
  synth::SessionRenderOptions o;
  o.frames = 1;
  return o;
}

TEST(SessionRenderOptions, CheckNamesTheFieldOfABadValue) {
  EXPECT_EQ(CheckMessage(OneFrame()), "");
  const auto message = [](auto change) {
    synth::SessionRenderOptions o = OneFrame();
    change(o);
    return CheckMessage(o);
  };
  EXPECT_EQ(message([](auto& o) { o.fps = 0; }), "SessionRenderOptions::fps = 0: must be positive");
  EXPECT_EQ(message([](auto& o) { o.frames = 0; }),
            "SessionRenderOptions::frames = 0: must be at least 1 (nothing to render)");
  EXPECT_EQ(message([](auto& o) { o.blur_samples = 0; }),
            "SessionRenderOptions::blur_samples = 0: must be at least 1 (1: no motion blur)");
  EXPECT_EQ(message([](auto& o) { o.exposure = 0.1; }),
            "SessionRenderOptions::exposure = 0.1: must be between 0 and one frame period (1 / fps s)");
  EXPECT_EQ(message([](auto& o) { o.jpeg_quality = 0; }), "SessionRenderOptions::jpeg_quality = 0: must be 1-100");
  EXPECT_EQ(message([](auto& o) {
              o.format = capture::PixelFormat::kGray8;
              o.jpeg_quality = 0;
            }),
            "");
  EXPECT_EQ(message([](auto& o) { o.studio.raster.edge_samples = 0; }),
            "RasterOptions::edge_samples = 0: must be at least 1");
  EXPECT_EQ(message([](auto& o) { o.studio.truth.visibility_grid = 0; }),
            "TruthOptions::visibility_grid = 0: must be at least 1");
}

TEST(BoardMotionOptions, CheckNamesTheFieldOfABadValue) {
  using Options = synth::BoardMotionOptions;
  EXPECT_EQ(CheckMessage(Options{}), "");
  EXPECT_EQ(CheckMessageWith<Options>([](auto& o) { o.views_per_camera = 0; }),
            "BoardMotionOptions::views_per_camera = 0: must be at least 1 (each camera needs a view of the board)");
  EXPECT_EQ(CheckMessageWith<Options>([](auto& o) { o.views_per_pair = -1; }),
            "BoardMotionOptions::views_per_pair = -1: must not be negative");
  EXPECT_EQ(CheckMessageWith<Options>([](auto& o) { o.max_tilt_deg = 80; }),
            "BoardMotionOptions::max_tilt_deg = 80: must be at least 0 and below 80 (degrees)");
  EXPECT_EQ(CheckMessageWith<Options>([](auto& o) { o.near_fill = 0; }),
            "BoardMotionOptions::near_fill = 0: must be in (0, 1]");
  EXPECT_EQ(CheckMessageWith<Options>([](auto& o) { o.far_fill = 1.5; }),
            "BoardMotionOptions::far_fill = 1.5: must be in (0, 1]");
  EXPECT_EQ(CheckMessageWith<Options>([](auto& o) { o.hold_seconds = -1; }),
            "BoardMotionOptions::hold_seconds = -1: must not be negative");
  EXPECT_EQ(CheckMessageWith<Options>([](auto& o) { o.floor_seconds = -1; }),
            "BoardMotionOptions::floor_seconds = -1: must not be negative");
  EXPECT_EQ(CheckMessageWith<Options>([](auto& o) { o.speed = 0; }), "BoardMotionOptions::speed = 0: must be positive");
  EXPECT_EQ(CheckMessageWith<Options>([](auto& o) { o.turn_speed_deg = 0; }),
            "BoardMotionOptions::turn_speed_deg = 0: must be positive");
  EXPECT_EQ(CheckMessageWith<Options>([](auto& o) { o.min_move_seconds = 0; }),
            "BoardMotionOptions::min_move_seconds = 0: must be positive");
}

class RenderOptions : public synth_test::ScratchTest {};

TEST_F(RenderOptions, ARenderRefusesOptionsThatFailTheirCheckBeforeWritingTheSession) {
  const calib::Rig rig = calib::ExampleRig("mono1");
  synth::SessionRenderOptions options = OneFrame();
  options.fps = 0;
  const hanim::Subject subject = synth_test::DefaultSubject();
  const hanim::Motion motion = hanim::HoldMotion(hanim::Skeleton::Build(1), 1, 30);
  EXPECT_THROW(synth::RenderSession((dir_ / "s").string(), motion, rig, hanim::DefaultMarkerSet(), subject, options),
               std::invalid_argument);
  EXPECT_FALSE(std::filesystem::exists(dir_ / "s"));

  const calib::Board board = calib::ReadBoard(HANIMCAP_SOURCE_DIR "/calib/boards/a4.yaml");
  synth::BoardMotion held;
  held.keys.resize(1);
  held.duration = 1;
  EXPECT_THROW(synth::RenderBoardSession((dir_ / "b").string(), board, rig, held, options), std::invalid_argument);
  EXPECT_FALSE(std::filesystem::exists(dir_ / "b"));
  synth::BoardMotionOptions motion_options;
  motion_options.speed = 0;
  EXPECT_THROW(synth::PlanBoardMotion(board, rig, motion_options), std::invalid_argument);
}

}  // namespace
}  // namespace hanimcap
