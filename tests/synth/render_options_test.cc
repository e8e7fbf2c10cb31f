// The render options' Check(): a value that cannot be rendered (no frame rate, no frames, no
// samples per pixel) is refused with its field named, before a session folder is written.
#include <filesystem>
#include <stdexcept>

#include <gtest/gtest.h>

#include "calib/board.h"
#include "calib/example_rigs.h"
#include "hanim/builtin_motions.h"
#include "synth/board_render.h"
#include "synth/session_render.h"
#include "tests/synth/check_message.h"
#include "tests/synth/synth_test_util.h"

namespace hanimcap {

namespace {

using synth_test::CheckMessage;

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
}

}  // namespace

}  // namespace hanimcap
