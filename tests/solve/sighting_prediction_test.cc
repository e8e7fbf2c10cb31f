#include "solve/sighting_prediction.h"

#include <cmath>
#include <map>
#include <set>
#include <stdexcept>
#include <utility>

#include <gtest/gtest.h>

#include "solve/motion_tracker.h"
#include "tests/option_check_util.h"
#include "tests/solve/projected_frame.h"

namespace hanimcap {
namespace {

using solve_test::Scene;

constexpr double kFps = 30;
constexpr double kSigmaPx = 0.3;  // a good detection's corner noise, as motion_tracker_test's

using CameraTag = std::pair<int, int>;

std::map<CameraTag, solve::TagSighting> ByCameraTag(const solve::InstantObservations& instant) {
  std::map<CameraTag, solve::TagSighting> out;
  for (const solve::TagSighting& s : instant.sightings) out[{s.rig_camera, s.tag}] = s;
  return out;
}

// The tags on the shanks and feet: what studio rigs see too small to decode.
bool OnLowerLeg(const Scene& scene, int tag) {
  const std::string& joint = scene.body.skeleton().joints().at(scene.tags.at(tag).joint).name;
  return joint == "l_knee" || joint == "r_knee" || joint == "l_ankle" || joint == "r_ankle";
}

// The options under which PredictSightings and solve_test::Project agree on what a camera sees.
solve::SightingPredictionOptions AsProjected() {
  solve::SightingPredictionOptions o;
  o.max_tilt_deg = solve_test::ProjectOptions{}.max_view_angle_deg;
  o.min_side_px = solve_test::ProjectOptions{}.min_side_px;
  o.border_px = 0;
  return o;
}

// With no sighting at all, every tag a camera faces, large enough and inside the image, is
// predicted at its exact projection: the same set the projection of the scene gives (a corner
// within half a pixel outside the image's last pixel centre, which Project keeps, aside).
TEST(PredictSightings, WithoutSightingsPredictsEveryTagTheCamerasSeeAtItsProjection) {
  const Scene scene;
  const hanim::Pose pose = solve_test::MotionPose(scene.body, "walk", 20);
  const auto seen = ByCameraTag(solve_test::Project(scene, pose, 0, 1));
  const std::vector<solve::PredictedSighting> predicted =
      solve::PredictSightings(scene.body, scene.tags, scene.rig, {}, pose, nullptr, AsProjected());
  ASSERT_GE(predicted.size(), 40u);
  EXPECT_LE(predicted.size(), seen.size());
  EXPECT_GE(predicted.size() + 2, seen.size());
  for (size_t i = 0; i < predicted.size(); ++i) {
    const solve::PredictedSighting& p = predicted[i];
    if (i > 0) {
      EXPECT_LT(CameraTag(predicted[i - 1].rig_camera, predicted[i - 1].tag), CameraTag(p.rig_camera, p.tag));
    }
    const auto it = seen.find({p.rig_camera, p.tag});
    ASSERT_NE(it, seen.end()) << "camera " << p.rig_camera << " tag " << p.tag << " is predicted but not seen";
    for (int k = 0; k < 4; ++k) EXPECT_NEAR((p.corners[k] - it->second.corners[k]).norm(), 0, 1e-9);
    // No segment is held by a sighting and there is no frame before: the free uncertainty alone.
    EXPECT_EQ(p.sigma_px, AsProjected().free_sigma_px);
  }
}

// A (camera, tag) some sighting reports is never predicted again; a tag on a segment that other
// sightings hold is as uncertain as held_sigma_px, one on a free segment by free_sigma_px plus its
// motion in the image since the frame before.
TEST(PredictSightings, PredictsOnlyTheMissingTagsAndTheFreeOnesAsLessCertain) {
  const Scene scene;
  const hanim::Pose before = solve_test::MotionPose(scene.body, "walk", 19);
  const hanim::Pose pose = solve_test::MotionPose(scene.body, "walk", 20);
  const auto all = ByCameraTag(solve_test::Project(scene, pose, 0, 1));
  // Every camera sees every other tag of the upper body; the lower legs are seen by none.
  solve_test::ProjectOptions upper_half;
  upper_half.keep = [&](int t) { return !OnLowerLeg(scene, t) && t % 2 == 0; };
  const solve::InstantObservations instant = solve_test::Project(scene, pose, 0, 1, upper_half);
  const auto sighted = ByCameraTag(instant);
  const std::vector<solve::PredictedSighting> predicted =
      solve::PredictSightings(scene.body, scene.tags, scene.rig, instant, pose, &before, AsProjected());
  int free = 0;
  for (const solve::PredictedSighting& p : predicted) {
    EXPECT_EQ(sighted.count({p.rig_camera, p.tag}), 0u) << "camera " << p.rig_camera << " tag " << p.tag;
    if (OnLowerLeg(scene, p.tag)) {
      ++free;
      EXPECT_GT(p.sigma_px, AsProjected().free_sigma_px) << "the walk moves every lower leg between frames";
    } else {
      EXPECT_EQ(p.sigma_px, AsProjected().held_sigma_px);
    }
  }
  EXPECT_GE(free, 10);
  EXPECT_GE(predicted.size() + sighted.size() + 2, all.size());
}

TEST(PredictSightings, RefusesOptionsThatFailTheirCheck) {
  using Options = solve::SightingPredictionOptions;
  using test_util::CheckMessageWith;
  EXPECT_EQ(test_util::CheckMessage(Options{}), "");
  EXPECT_NE(CheckMessageWith<Options>([](Options& o) { o.max_tilt_deg = 90; }).find("max_tilt_deg"), std::string::npos);
  EXPECT_NE(CheckMessageWith<Options>([](Options& o) { o.held_sigma_px = 0; }).find("held_sigma_px"),
            std::string::npos);
  EXPECT_NE(CheckMessageWith<Options>([](Options& o) { o.rounds = -1; }).find("rounds"), std::string::npos);
  EXPECT_NE(CheckMessageWith<Options>([](Options& o) { o.max_moved_sigmas = NAN; }).find("max_moved_sigmas"),
            std::string::npos);
  EXPECT_EQ(CheckMessageWith<Options>([](Options& o) { o.border_px = 0; }), "");
  // PredictSightings checks them first.
  const Scene scene;
  const hanim::Pose pose = solve_test::MotionPose(scene.body, "walk", 20);
  Options bad;
  bad.min_side_px = -1;
  EXPECT_NE(test_util::InvalidArgumentMessage([&] {
              solve::PredictSightings(scene.body, scene.tags, scene.rig, {}, pose, nullptr, bad);
            }).find("min_side_px"),
            std::string::npos);
}

// A walk whose lower legs no detection sees, as the studio rigs' 6-12 px shank and foot tags.
struct HiddenLegs {
  Scene scene;
  hanim::Motion motion = hanim::BuiltinMotion("walk", scene.body.skeleton(), 2, kFps);
  std::vector<solve::InstantObservations> detected;   // the lower legs' tags left out
  std::vector<solve::InstantObservations> projected;  // every tag, with the same noise

  explicit HiddenLegs(int count) {
    solve_test::ProjectOptions upper;
    upper.keep = [this](int t) { return !OnLowerLeg(scene, t); };
    for (int i = 0; i < count; ++i) {
      detected.push_back(solve_test::Project(scene, motion.frames.at(i), kSigmaPx, 300 + i, upper));
      projected.push_back(solve_test::Project(scene, motion.frames.at(i), kSigmaPx, 300 + i));
      for (auto* f : {&detected.back(), &projected.back()}) {
        f->instant = i;
        f->t_ns = motion.t_ns.at(i);
      }
    }
  }

  // The mean distance (mm) of the lower legs' tag centres at `pose` from those at frame i's truth.
  double LowerLegTagErrorMm(const hanim::Pose& pose, int i) const {
    const auto solved = solve::TagCornersAt(scene.body, scene.tags, pose);
    const auto truth = solve::TagCornersAt(scene.body, scene.tags, motion.frames.at(i));
    double sum = 0;
    int n = 0;
    for (size_t t = 0; t < scene.tags.size(); ++t) {
      if (!OnLowerLeg(scene, static_cast<int>(t))) continue;
      for (int k = 0; k < 4; ++k) sum += (solved[t][k] - truth[t][k]).norm() / 4;
      ++n;
    }
    return 1e3 * sum / n;
  }
};

// A finder that answers each prediction with what a camera shows at (camera, tag), when it
// shows anything: `shown` maps a predicted (camera, tag) to the sighting found for it.
solve::PredictedSightingFinder Showing(const std::map<CameraTag, solve::TagSighting>* shown) {
  return [shown](const solve::InstantObservations&, const std::vector<solve::PredictedSighting>& predicted) {
    std::vector<solve::TagSighting> found;
    for (const solve::PredictedSighting& p : predicted) {
      const auto it = shown->find({p.rig_camera, p.tag});
      if (it == shown->end()) continue;
      solve::TagSighting s = it->second;
      s.rig_camera = p.rig_camera;
      s.tag = p.tag;
      s.predicted = capture::Prediction::kAligned;
      found.push_back(s);
    }
    return found;
  };
}

// The lower legs, unseen by the detections, are found where the body model predicts them and
// brought back within millimetres; without the search they drift with the constant-velocity
// prediction. Every found sighting is kept: they are where the prediction put them.
TEST(MotionTracker, FindsTheTagsThePoseMissesAtTheirPredictionsAndSolvesWithThem) {
  const HiddenLegs walk(24);
  const solve::PoseSolver solver(walk.scene.body, walk.scene.tags, walk.scene.rig);
  std::map<CameraTag, solve::TagSighting> shown;
  solve::MotionSolveOptions with_search;
  with_search.find_predicted = Showing(&shown);
  solve::MotionTracker searching(solver, with_search), blind(solver);
  double searched_mm = 0, blind_mm = 0;
  for (size_t i = 0; i < walk.detected.size(); ++i) {
    shown = ByCameraTag(walk.projected[i]);
    hanim::Pose a, b;
    const solve::SolvedFrame f = searching.Step(walk.detected[i], &a);
    blind.Step(walk.detected[i], &b);
    if (i == 0) continue;  // the first frame is initialised, with nothing before it to predict from
    EXPECT_GT(f.predicted.size(), 0u) << i;
    EXPECT_EQ(f.predicted_dropped, 0) << i;
    EXPECT_EQ(f.stats.sightings, static_cast<int>(walk.detected[i].sightings.size() + f.predicted.size())) << i;
    for (const solve::TagSighting& s : f.predicted) EXPECT_TRUE(OnLowerLeg(walk.scene, s.tag)) << i;
    searched_mm += walk.LowerLegTagErrorMm(a, static_cast<int>(i));
    blind_mm += walk.LowerLegTagErrorMm(b, static_cast<int>(i));
  }
  const int n = static_cast<int>(walk.detected.size()) - 1;
  searched_mm /= n;
  blind_mm /= n;
  // Measured 0.54 mm with the search against 14.8 mm without (0.3 px corner noise at f = 800 px
  // and 3 m is about 1 mm of one corner).
  EXPECT_LT(searched_mm, 1.5);
  EXPECT_GT(blind_mm, 5 * searched_mm);
  EXPECT_EQ(searching.summary().predicted_dropped, 0);
  EXPECT_GE(searching.summary().predictions, searching.summary().predicted);
}

// Identity comes from the body model: a finder that answers each lower-leg prediction with the
// other leg's tag of the same place (the mirror image, as a search that latched onto the wrong leg
// would) has every such sighting refused, and the frame is solved as without the search.
TEST(MotionTracker, RefusesFoundSightingsThatAreNotWhereTheyWerePredicted) {
  const HiddenLegs walk(12);
  const solve::PoseSolver solver(walk.scene.body, walk.scene.tags, walk.scene.rig);
  // Tags of the left and right lower leg pair up by their order in the marker set.
  std::vector<int> left, right;
  for (size_t t = 0; t < walk.scene.tags.size(); ++t) {
    if (!OnLowerLeg(walk.scene, static_cast<int>(t))) continue;
    const char side = walk.scene.body.skeleton().joints()[walk.scene.tags[t].joint].name[0];
    (side == 'l' ? left : right).push_back(static_cast<int>(t));
  }
  ASSERT_EQ(left.size(), right.size());
  ASSERT_FALSE(left.empty());
  std::map<CameraTag, solve::TagSighting> shown;
  solve::MotionSolveOptions with_search;
  with_search.find_predicted = Showing(&shown);
  solve::MotionTracker searching(solver, with_search), blind(solver);
  int offered = 0;
  for (size_t i = 0; i < walk.detected.size(); ++i) {
    const auto all = ByCameraTag(walk.projected[i]);
    shown.clear();
    for (size_t k = 0; k < left.size(); ++k) {
      for (int c = 0; c < static_cast<int>(walk.scene.rig.cameras.size()); ++c) {
        if (all.count({c, right[k]})) shown[{c, left[k]}] = all.at({c, right[k]});
        if (all.count({c, left[k]})) shown[{c, right[k]}] = all.at({c, left[k]});
      }
    }
    hanim::Pose a, b;
    const solve::SolvedFrame f = searching.Step(walk.detected[i], &a);
    const solve::SolvedFrame g = blind.Step(walk.detected[i], &b);
    EXPECT_TRUE(f.predicted.empty()) << i;
    offered += f.predicted_dropped;
    EXPECT_EQ(f.stats.rms_px, g.stats.rms_px) << i;
  }
  EXPECT_GE(offered, 20);
  EXPECT_EQ(searching.summary().predicted, 0);
  EXPECT_EQ(searching.summary().predicted_dropped, offered);
}

// A tag a camera's search keeps missing (here: the finder never finds anything, as for a tag the
// body covers) is searched for after 1, 2, 4 and 8 frames, then every 8th: at most 6 searches in
// 24 frames instead of 24. With max_skipped_frames 0 every prediction is searched for.
TEST(MotionTracker, BacksOffFromTagsItsSearchKeepsMissing) {
  const HiddenLegs walk(24);
  const solve::PoseSolver solver(walk.scene.body, walk.scene.tags, walk.scene.rig);
  std::map<CameraTag, std::vector<int>> asked;
  int frame = 0;
  solve::MotionSolveOptions options;
  options.find_predicted = [&](const solve::InstantObservations&, const std::vector<solve::PredictedSighting>& p) {
    for (const solve::PredictedSighting& s : p) asked[{s.rig_camera, s.tag}].push_back(frame);
    return std::vector<solve::TagSighting>{};
  };
  const auto run = [&](int max_skipped) {
    asked.clear();
    options.prediction.max_skipped_frames = max_skipped;
    solve::MotionTracker tracker(solver, options);
    for (frame = 0; frame < static_cast<int>(walk.detected.size()); ++frame) {
      hanim::Pose pose;
      tracker.Step(walk.detected[frame], &pose);
    }
    return tracker.summary();
  };
  const solve::MotionSolveSummary every = run(0);
  EXPECT_EQ(every.predictions_skipped, 0);
  int throughout = 0;  // tags predicted in every frame
  for (const auto& [key, frames] : asked) throughout += frames.size() == walk.detected.size();
  EXPECT_GE(throughout, 10);

  const solve::MotionSolveSummary backing_off = run(7);
  int as_scheduled = 0;
  for (const auto& [key, frames] : asked) {
    EXPECT_LE(frames.size(), 6u) << "camera " << key.first << " tag " << key.second;
    as_scheduled += frames == std::vector<int>{0, 1, 3, 7, 15, 23};
  }
  // Nothing is ever found, so both runs solve the same poses and predict the same tags.
  EXPECT_EQ(as_scheduled, throughout);
  EXPECT_LT(backing_off.predictions, every.predictions / 2);
  EXPECT_EQ(backing_off.predictions + backing_off.predictions_skipped, every.predictions);
}

}  // namespace
}  // namespace hanimcap
