// Forward kinematics speed: what every pose-solver residual evaluation pays (double, and ceres::Jet
// for automatic differentiation).
#include <random>

#include <benchmark/benchmark.h>
#include <ceres/jet.h>

#include "hanim/body.h"
#include "hanim/markers.h"

namespace hanimcap::bench {
namespace {

template <typename T>
hanim::PoseT<T> RandomPose(int joints) {
  std::mt19937 rng(1);
  std::normal_distribution<double> n(0, 0.3);
  hanim::PoseT<T> pose = hanim::PoseT<T>::Identity(joints);
  for (auto& q : pose.rotations) {
    const Eigen::Quaterniond d = Eigen::Quaterniond(1, n(rng), n(rng), n(rng)).normalized();
    q = Eigen::Quaternion<T>(T(d.w()), T(d.x()), T(d.y()), T(d.z()));
  }
  return pose;
}

// All 57 tags' corners of the default marker set on the LOA 1 body.
template <typename T>
void BM_TagCorners(benchmark::State& state) {
  const hanim::Body body(hanim::Skeleton::Build(1));
  const auto tags = hanim::PlaceTags(body, hanim::DefaultMarkerSet());
  const hanim::PoseT<T> pose = RandomPose<T>(body.num_joints());
  std::vector<hanim::RigidT<T>> world;
  for (auto _ : state) {
    hanim::SegmentTransforms(body, pose, &world);
    for (const auto& tag : tags) benchmark::DoNotOptimize(hanim::TagCornersInWorld(tag, world));
  }
  state.counters["corners"] = 4.0 * tags.size();
}

BENCHMARK(BM_TagCorners<double>)->Name("TagCorners/loa1/double");
BENCHMARK(BM_TagCorners<ceres::Jet<double, 6>>)->Name("TagCorners/loa1/jet6");

}  // namespace
}  // namespace hanimcap::bench

BENCHMARK_MAIN();
