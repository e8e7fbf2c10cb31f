#include "synth/subject_variation.h"

#include <algorithm>
#include <cmath>
#include <map>

#include <Eigen/Geometry>

#include "hanim/skeleton.h"
#include "synth/random.h"

namespace hanimcap::synth {
namespace {

// "l_thigh" and "r_thigh" share one proportion draw; midline segments have their own.
std::string PairName(const std::string& segment) {
  if (segment.rfind("l_", 0) == 0 || segment.rfind("r_", 0) == 0) return segment.substr(2);
  return segment;
}

// Two unit vectors perpendicular to n and to each other.
void Tangents(const Eigen::Vector3d& n, Eigen::Vector3d* t1, Eigen::Vector3d* t2) {
  const Eigen::Vector3d helper = std::abs(n.y()) < 0.9 ? Eigen::Vector3d::UnitY() : Eigen::Vector3d::UnitX();
  *t1 = n.cross(helper).normalized();
  *t2 = n.cross(*t1);
}

}  // namespace

hanim::Subject NominalSubject(const hanim::MarkerSet& markers, int loa, hanim::Table table) {
  hanim::Subject s;
  s.name = "nominal";
  s.loa = loa;
  s.table = table;
  s.markers = markers;
  // Every scale written out (all 1): the file then says what body it is without knowing the default.
  const hanim::Skeleton skeleton = hanim::Skeleton::Build(loa, table);
  for (const hanim::Joint& j : skeleton.joints()) s.segment_scales[j.segment] = 1.0;
  return s;
}

hanim::Subject DrawSubject(const hanim::MarkerSet& nominal, int loa, hanim::Table table, uint64_t seed,
                           const SubjectVariationOptions& o) {
  constexpr double kClip = 2.5;
  hanim::Subject s = NominalSubject(nominal, loa, table);
  s.name = "synthetic-" + std::to_string(seed);

  Rng rng = MakeRng(seed, Stream::kSubject);
  const double height = ClippedNormal(rng, 1, o.height_sigma, kClip);
  const hanim::Skeleton skeleton = hanim::Skeleton::Build(loa, table);
  // Draws in skeleton order, one per pair on its first segment, so the result is defined.
  std::map<std::string, double> pair_factor;
  for (const hanim::Joint& j : skeleton.joints()) {
    const std::string pair = PairName(j.segment);
    if (!pair_factor.count(pair)) pair_factor[pair] = ClippedNormal(rng, 1, o.segment_sigma, kClip);
    const double asymmetry = ClippedNormal(rng, 1, o.asymmetry_sigma, kClip);
    s.segment_scales[j.segment] = height * pair_factor[pair] * asymmetry;
  }

  Rng mounts = MakeRng(seed, Stream::kMounts);
  for (hanim::TagMount& t : s.markers.tags) {
    const Eigen::Vector3d n = t.normal.normalized();
    Eigen::Vector3d t1, t2;
    Tangents(n, &t1, &t2);
    const double dx = Normal(mounts, 0, o.mount_position_sigma);
    const double dy = Normal(mounts, 0, o.mount_position_sigma);
    const double tilt1 = Normal(mounts, 0, o.mount_tilt_sigma);
    const double tilt2 = Normal(mounts, 0, o.mount_tilt_sigma);
    const double turn = Normal(mounts, 0, o.mount_rotation_sigma);
    const double standoff = Normal(mounts, 0, o.mount_standoff_sigma);
    t.offset += dx * t1 + dy * t2;
    t.normal = (Eigen::AngleAxisd(tilt1, t1) * Eigen::AngleAxisd(tilt2, t2) * n).normalized();
    t.rotation += turn;
    t.standoff = std::max(0.0005, t.standoff + standoff);
  }
  return s;
}

}  // namespace hanimcap::synth
