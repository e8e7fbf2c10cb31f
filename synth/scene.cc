#include "synth/scene.h"

#include <cmath>

namespace hanimcap::synth {
namespace {

NormBox BoxOf(const Eigen::Vector3d& lo, const Eigen::Vector3d& hi) {
  NormBox box = NormBox::Empty();
  for (int k = 0; k < 8; ++k)
    AddPoint(&box, Eigen::Vector3d(k & 1 ? hi.x() : lo.x(), k & 2 ? hi.y() : lo.y(), k & 4 ? hi.z() : lo.z()));
  return box;
}

NormBox ConeBox(const SolidView& s) {
  return BoxOf((s.a.array() - s.ra).min(s.b.array() - s.rb), (s.a.array() + s.ra).max(s.b.array() + s.rb));
}

NormBox EllipsoidBox(const SolidView& s) {
  // Half extents of the ellipsoid's axis-aligned bounding box.
  const Eigen::Vector3d half = (s.axes * s.radii.asDiagonal()).rowwise().norm();
  return BoxOf(s.center - half, s.center + half);
}

// Where the ray from the camera centre along `d` meets the plane of a tag or card (origin, axes ex
// ey in it, normal ez): the distance t, the point's plane coordinates and the ray's cosine with
// the normal (negative: the front is hit); kMiss when the plane is edge-on or behind the camera.
template <typename Flat>
double IntersectFlat(const Flat& v, const Eigen::Vector3d& d, double* x, double* y, double* denom) {
  *denom = v.ez.dot(d);
  if (std::abs(*denom) < 1e-12) return kMiss;
  const double t = v.ez.dot(v.origin) / *denom;
  if (!(t > 0)) return kMiss;
  const Eigen::Vector3d q = t * d - v.origin;
  *x = v.ex.dot(q);
  *y = v.ey.dot(q);
  return t;
}

double IntersectTag(const TagView& v, const Eigen::Vector3d& d, Hit* hit) {
  double x, y, denom;
  const double t = IntersectFlat(v, d, &x, &y, &denom);
  const double h = v.pattern->half_extent;
  if (t == kMiss || std::abs(x) > h || std::abs(y) > h) return kMiss;
  if (hit) {
    int column, row;
    v.pattern->CellAt(x, y, &column, &row);
    hit->region = (uint32_t(column + 512) & 0x3ff) << 10 | (uint32_t(row + 512) & 0x3ff);
    hit->white = v.pattern->IsWhite(column, row);
    hit->front = denom < 0;
  }
  return t;
}

double IntersectCard(const CardView& v, const Eigen::Vector3d& d, Hit* hit) {
  double x, y, denom;
  const double t = IntersectFlat(v, d, &x, &y, &denom);
  if (t == kMiss || std::abs(x) > v.half_x || std::abs(y) > v.half_y) return kMiss;
  if (hit) {
    hit->region = 0;
    hit->white = true;
    hit->front = denom < 0;
  }
  return t;
}

double IntersectSolid(const SolidView& s, const Eigen::Vector3d& d, Eigen::Vector3d* normal) {
  const Eigen::Vector3d o = Eigen::Vector3d::Zero();
  if (s.kind == Solid::Kind::kRoundCone) return IntersectRoundCone(o, d, s.a, s.b, s.ra, s.rb, normal);
  return IntersectEllipsoid(o, d, s.center, s.axes, s.radii, normal);
}

}  // namespace

CameraScene MakeCameraScene(const Figure& figure, const std::vector<hanim::Rigid>& world,
                            const calib::RigCamera& camera, const Lighting& lighting, const TagMaterials& materials) {
  CameraScene scene;
  scene.lighting = lighting;
  scene.materials = materials;
  const Eigen::Isometry3d T_cam_world = camera.T_world_cam.inverse();
  const Eigen::Matrix3d R_cam_world = T_cam_world.rotation();
  scene.to_light_cam = R_cam_world * lighting.to_light;

  for (const Solid& s : figure.solids) {
    const hanim::Rigid& W = world[s.joint];
    const Eigen::Matrix3d R = R_cam_world * W.rotation.toRotationMatrix();
    const auto to_cam = [&](const Eigen::Vector3d& p) -> Eigen::Vector3d { return T_cam_world * (W * p); };
    SolidView v;
    v.kind = s.kind;
    v.albedo = s.albedo;
    if (s.kind == Solid::Kind::kRoundCone) {
      v.a = to_cam(s.a);
      v.b = to_cam(s.b);
      v.ra = s.ra;
      v.rb = s.rb;
      v.box = ConeBox(v);
    } else {
      v.center = to_cam(s.center);
      v.axes = R * s.axes;
      v.radii = s.radii;
      v.box = EllipsoidBox(v);
    }
    scene.solids.push_back(v);
  }

  for (size_t i = 0; i < figure.tags.size(); ++i) {
    const hanim::PlacedTag& tag = figure.tags[i];
    const hanim::Rigid T_world_tag = world[tag.joint] * tag.T_rest_tag;
    const Eigen::Matrix3d R = R_cam_world * T_world_tag.rotation.toRotationMatrix();
    scene.tags.push_back(
        MakeTagView(static_cast<int>(i), figure.patterns[i], tag.size / 2, T_cam_world * T_world_tag.translation, R));
  }
  return scene;
}

TagView MakeTagView(int tag, const TagPattern& pattern, double half_size, const Eigen::Vector3d& origin,
                    const Eigen::Matrix3d& R) {
  TagView v;
  v.tag = tag;
  v.pattern = &pattern;
  v.half_size = half_size;
  v.origin = origin;
  v.ex = R.col(0);
  v.ey = R.col(1);
  v.ez = R.col(2);
  v.box = NormBox::Empty();
  const double h = pattern.half_extent;
  for (int k = 0; k < 4; ++k) AddPoint(&v.box, v.origin + (k & 1 ? h : -h) * v.ex + (k & 2 ? h : -h) * v.ey);
  return v;
}

CardView MakeCardView(const Eigen::Isometry3d& T_world_card, double half_x, double half_y,
                      const calib::RigCamera& camera) {
  const Eigen::Isometry3d T_cam_card = camera.T_world_cam.inverse() * T_world_card;
  const Eigen::Matrix3d R = T_cam_card.rotation();
  CardView v;
  v.origin = T_cam_card.translation();
  v.ex = R.col(0);
  v.ey = R.col(1);
  v.ez = R.col(2);
  v.half_x = half_x;
  v.half_y = half_y;
  v.box = NormBox::Empty();
  for (int k = 0; k < 4; ++k)
    AddPoint(&v.box, v.origin + (k & 1 ? half_x : -half_x) * v.ex + (k & 2 ? half_y : -half_y) * v.ey);
  return v;
}

Hit Trace(const CameraScene& scene, const Eigen::Vector3d& d, const int* objects, int count) {
  Hit best;
  const int num_solids = static_cast<int>(scene.solids.size());
  const int num_tags = static_cast<int>(scene.tags.size());
  for (int k = 0; k < count; ++k) {
    const int obj = objects[k];
    if (obj < num_solids) {
      Eigen::Vector3d n;
      const double t = IntersectSolid(scene.solids[obj], d, &n);
      if (t < best.t) {
        best.t = t;
        best.object = obj;
        best.region = 0;
        best.normal = n;
      }
    } else {
      Hit h;
      const double t = obj < num_solids + num_tags ? IntersectTag(scene.tags[obj - num_solids], d, &h)
                                                   : IntersectCard(scene.cards[obj - num_solids - num_tags], d, &h);
      if (t < best.t) {
        h.t = t;
        h.object = obj;
        best = h;
      }
    }
  }
  return best;
}

float Shade(const CameraScene& scene, const Hit& hit) {
  const int num_solids = static_cast<int>(scene.solids.size());
  double albedo;
  Eigen::Vector3d n;
  if (hit.object < num_solids) {
    albedo = scene.solids[hit.object].albedo;
    n = hit.normal;
  } else {
    const int num_tags = static_cast<int>(scene.tags.size());
    const Eigen::Vector3d& ez = hit.object < num_solids + num_tags ? scene.tags[hit.object - num_solids].ez
                                                                   : scene.cards[hit.object - num_solids - num_tags].ez;
    albedo = hit.front ? (hit.white ? scene.materials.paper : scene.materials.ink) : scene.materials.backing;
    n = hit.front ? ez : Eigen::Vector3d(-ez);
  }
  const double c = n.dot(scene.to_light_cam);
  return static_cast<float>(albedo * (scene.lighting.ambient + scene.lighting.diffuse * (c > 0 ? c : 0)));
}

bool Occluded(const CameraScene& scene, const Eigen::Vector3d& p, const int* objects, int count, int skip) {
  const double dist = p.norm();
  const Eigen::Vector3d d = p / dist;
  // A hit within a micrometre of p is p's own surface, not an occluder in front of it.
  const double limit = dist - 1e-6;
  const int num_solids = static_cast<int>(scene.solids.size());
  const int num_tags = static_cast<int>(scene.tags.size());
  for (int k = 0; k < count; ++k) {
    const int obj = objects[k];
    if (obj == skip) continue;
    const double t = obj < num_solids ? IntersectSolid(scene.solids[obj], d, nullptr)
                     : obj < num_solids + num_tags
                         ? IntersectTag(scene.tags[obj - num_solids], d, nullptr)
                         : IntersectCard(scene.cards[obj - num_solids - num_tags], d, nullptr);
    if (t < limit) return true;
  }
  return false;
}

}  // namespace hanimcap::synth
