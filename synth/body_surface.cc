#include "synth/body_surface.h"

#include <algorithm>
#include <cmath>
#include <optional>
#include <string>

#include "hanim/annex.h"
#include "synth/intersect.h"

namespace hanimcap::synth {
namespace {

// The joint that carries segment `segment` (an H-Anim 1.1 name, possibly of LOA 3) at the body's
// LOA: its own joint if present, else the nearest present ancestor's; -1 if unknown.
int CarryingJoint(const hanim::Skeleton& skeleton, const std::string& segment) {
  const auto& tree = hanim::JointTree();
  const hanim::JointInfo* j = nullptr;
  for (const auto& info : tree) {
    if (info.segment == segment) j = &info;
  }
  while (j != nullptr) {
    const int index = skeleton.JointIndex(j->name);
    if (index >= 0) return index;
    const hanim::JointInfo* parent = nullptr;
    for (const auto& info : tree) {
      if (info.name == j->parent) parent = &info;
    }
    j = parent;
  }
  return -1;
}

// Looks landmarks up by name; a recipe whose landmarks are missing at this LOA is skipped.
class Landmarks {
 public:
  explicit Landmarks(const hanim::Body& body) : body_(body) {}

  std::optional<Eigen::Vector3d> Joint(const char* name) const {
    const int j = body_.skeleton().JointIndex(name);
    if (j < 0) return std::nullopt;
    return body_.center(j);
  }
  std::optional<Eigen::Vector3d> Site(const char* name) const {
    const int s = body_.skeleton().SiteIndex(name);
    if (s < 0) return std::nullopt;
    return body_.site(s);
  }

 private:
  const hanim::Body& body_;
};

// A rotation whose first column is `u` and second the part of `v` perpendicular to it.
Eigen::Matrix3d Frame(const Eigen::Vector3d& u, const Eigen::Vector3d& v) {
  Eigen::Matrix3d R;
  R.col(0) = u.normalized();
  R.col(1) = (v - v.dot(R.col(0)) * R.col(0)).normalized();
  R.col(2) = R.col(0).cross(R.col(1));
  return R;
}

Solid Cone(int joint, const Eigen::Vector3d& a, double ra, const Eigen::Vector3d& b, double rb, float albedo) {
  Solid s;
  s.kind = Solid::Kind::kRoundCone;
  s.joint = joint;
  s.a = a;
  s.b = b;
  s.ra = ra;
  s.rb = rb;
  s.albedo = albedo;
  return s;
}

Solid Ellipsoid(int joint, const Eigen::Vector3d& c, const Eigen::Matrix3d& axes, const Eigen::Vector3d& radii,
                float albedo) {
  Solid s;
  s.kind = Solid::Kind::kEllipsoid;
  s.joint = joint;
  s.center = c;
  s.axes = axes;
  s.radii = radii;
  s.albedo = albedo;
  return s;
}

// The shapes of the LOA 1 segments. Sizes come from the landmarks where the landmarks say them
// (widths between hip bones, depths between front and back sites); the rest are the default
// body's (radii of limbs), scaled by the segment's scale. One side is built at a time: `side` is
// "l" or "r".
void AddLimbs(const hanim::Body& body, const Landmarks& L, const BodySurfaceOptions& o, const std::string& side,
              std::vector<Solid>* out) {
  const hanim::Skeleton& sk = body.skeleton();
  const auto J = [&](const std::string& n) { return L.Joint((side + "_" + n).c_str()); };
  const auto S = [&](const std::string& n) { return L.Site((side + "_" + n).c_str()); };
  const auto carrier = [&](const std::string& segment) { return CarryingJoint(sk, side + "_" + segment); };
  const auto scale = [&](int joint) { return joint >= 0 ? body.segment_scales()[joint] : 1.0; };

  const auto shoulder = J("shoulder"), elbow = J("elbow"), wrist = J("wrist");
  const auto hip = J("hip"), knee = J("knee"), ankle = J("ankle"), midtarsal = J("midtarsal");

  // Shoulder girdle: from inside the chest out over the shoulder joint (a deltoid).
  if (shoulder) {
    const int j = carrier("clavicle");
    const double s = scale(j);
    const Eigen::Vector3d inner(0.35 * shoulder->x(), shoulder->y() - 0.01 * s, shoulder->z());
    out->push_back(Cone(j, inner, 0.06 * s, *shoulder, 0.05 * s, o.shirt_albedo));
  }
  if (shoulder && elbow) {
    const int j = carrier("upperarm");
    const double s = scale(j);
    out->push_back(Cone(j, *shoulder, 0.047 * s, *elbow, 0.037 * s, o.shirt_albedo));
  }
  if (elbow && wrist) {
    const int j = carrier("forearm");
    const double s = scale(j);
    out->push_back(Cone(j, *elbow, 0.037 * s, *wrist, 0.025 * s, o.skin_albedo));
  }
  // Hand: a flat ellipsoid from the wrist to the fingertips, as wide as the knuckles.
  const auto tip = S("hand_tip"), pha2 = S("metacarpal_pha2"), pha5 = S("metacarpal_pha5");
  if (wrist && tip && pha2 && pha5) {
    const int j = carrier("hand");
    const double s = scale(j);
    const Eigen::Vector3d along = *tip - *wrist;
    const Eigen::Matrix3d R = Frame(along, *pha2 - *pha5);
    const double width = std::clamp(0.5 * (*pha2 - *pha5).norm() + 0.005 * s, 0.03 * s, 0.055 * s);
    out->push_back(
        Ellipsoid(j, *wrist + 0.47 * along, R, Eigen::Vector3d(0.55 * along.norm(), width, 0.018 * s), o.skin_albedo));
  }
  if (hip && knee) {
    const int j = carrier("thigh");
    const double s = scale(j);
    out->push_back(Cone(j, *hip, 0.083 * s, *knee, 0.05 * s, o.trousers_albedo));
  }
  if (knee && ankle) {
    const int j = carrier("calf");
    const double s = scale(j);
    out->push_back(Cone(j, *knee, 0.05 * s, *ankle, 0.032 * s, o.trousers_albedo));
  }
  // Feet: the heel block under the ankle and the front of the foot, flat ellipsoids along the foot.
  const auto heel = S("calcaneous_post"), foot_tip = S("middistal_tip"), pha1 = S("metatarsal_pha1"),
             tpha5 = S("metatarsal_pha5");
  if (ankle && heel && midtarsal) {
    const int j = carrier("hindfoot");
    const double s = scale(j);
    Eigen::Vector3d along = *midtarsal - *heel;
    along.y() = 0;
    const Eigen::Matrix3d R = Frame(along, Eigen::Vector3d::UnitY());
    const double length = 0.5 * along.norm() + 0.02 * s;
    Eigen::Vector3d c = 0.5 * (*heel + *midtarsal);
    c.x() = ankle->x();
    c.y() = 0.5 * ankle->y();
    out->push_back(Ellipsoid(j, c, R, Eigen::Vector3d(length, 0.05 * s, 0.04 * s), o.shoe_albedo));
  }
  if (midtarsal && foot_tip && pha1 && tpha5) {
    const int j = carrier("middistal");
    const double s = scale(j);
    Eigen::Vector3d along = *foot_tip - *midtarsal;
    along.y() = 0;
    const Eigen::Matrix3d R = Frame(along, Eigen::Vector3d::UnitY());
    Eigen::Vector3d c = *midtarsal + 0.5 * along;
    c.y() = 0.022 * s;
    const double width = std::clamp(0.5 * std::abs(pha1->x() - tpha5->x()) + 0.005 * s, 0.03 * s, 0.06 * s);
    out->push_back(Ellipsoid(j, c, R, Eigen::Vector3d(0.5 * along.norm() + 0.015 * s, 0.03 * s, width), o.shoe_albedo));
  }
}

void AddTrunkAndHead(const hanim::Body& body, const Landmarks& L, const BodySurfaceOptions& o,
                     std::vector<Solid>* out) {
  const hanim::Skeleton& sk = body.skeleton();
  const auto scale = [&](int joint) { return joint >= 0 ? body.segment_scales()[joint] : 1.0; };
  const Eigen::Matrix3d I = Eigen::Matrix3d::Identity();

  // Pelvis: between the hip bones' crests and the crotch, as deep as front and back spines.
  {
    const auto la = L.Site("l_asis"), ra = L.Site("r_asis"), lp = L.Site("l_psis"), rp = L.Site("r_psis");
    const auto li = L.Site("l_iliocristale"), ri = L.Site("r_iliocristale"), lt = L.Site("l_trochanterion"),
               rt = L.Site("r_trochanterion"), crotch = L.Site("crotch");
    const int j = CarryingJoint(sk, "pelvis");
    if (la && ra && lp && rp && li && ri && lt && rt && crotch && j >= 0) {
      const double top = 0.5 * (li->y() + ri->y());
      const double front = 0.5 * (la->z() + ra->z());
      const double back = 0.5 * (lp->z() + rp->z());
      const Eigen::Vector3d c(0.5 * (li->x() + ri->x()), 0.5 * (top + crotch->y()), 0.5 * (front + back));
      const Eigen::Vector3d r(0.49 * (lt->x() - rt->x()), 0.5 * (top - crotch->y()) + 0.015 * scale(j),
                              0.5 * (front - back));
      out->push_back(Ellipsoid(j, c, I, r.cwiseAbs(), o.trousers_albedo));
    }
  }
  // Abdomen: from the hip crests to the lowest ribs, navel to small of the back.
  {
    const auto li = L.Site("l_iliocristale"), ri = L.Site("r_iliocristale"), lr = L.Site("l_rib10"),
               rr = L.Site("r_rib10"), navel = L.Site("navel"), waist = L.Site("waist_preferred_post");
    const int j = CarryingJoint(sk, "l3");
    if (li && ri && lr && rr && navel && waist && j >= 0) {
      const double bottom = 0.5 * (li->y() + ri->y());
      const double top = 0.5 * (lr->y() + rr->y());
      const Eigen::Vector3d c(0.5 * (li->x() + ri->x()), 0.5 * (bottom + top), 0.5 * (navel->z() + waist->z()));
      const Eigen::Vector3d r(0.43 * (li->x() - ri->x()), 0.5 * (top - bottom) + 0.05 * scale(j),
                              0.5 * (navel->z() - waist->z()));
      out->push_back(Ellipsoid(j, c, I, r.cwiseAbs(), o.shirt_albedo));
    }
  }
  // Chest: from the lowest ribs to the base of the neck, as wide as the armpits, nipples to spine.
  {
    const auto lr = L.Site("l_rib10"), rr = L.Site("r_rib10"), ln = L.Site("l_neck_base"), rn = L.Site("r_neck_base"),
               lax = L.Site("l_axilla_ant"), rax = L.Site("r_axilla_ant"), lth = L.Site("l_thelion"),
               rth = L.Site("r_thelion"), spine = L.Site("rib10_midspine");
    const int j = CarryingJoint(sk, "t6");
    if (lr && rr && ln && rn && lax && rax && lth && rth && spine && j >= 0) {
      const double bottom = 0.5 * (lr->y() + rr->y());
      const double top = 0.5 * (ln->y() + rn->y());
      const double front = 0.5 * (lth->z() + rth->z());
      const Eigen::Vector3d c(0.5 * (lax->x() + rax->x()), 0.5 * (bottom + top), 0.5 * (front + spine->z()));
      const Eigen::Vector3d r(0.5 * (lax->x() - rax->x()) + 0.01 * scale(j), 0.5 * (top - bottom) + 0.03 * scale(j),
                              0.5 * (front - spine->z()));
      out->push_back(Ellipsoid(j, c, I, r.cwiseAbs(), o.shirt_albedo));
    }
  }
  // Neck: from inside the chest to the base of the skull.
  {
    const auto ln = L.Site("l_neck_base"), rn = L.Site("r_neck_base"), skullbase = L.Joint("skullbase");
    const int j = CarryingJoint(sk, "c4");
    if (ln && rn && skullbase && j >= 0) {
      const double s = scale(j);
      Eigen::Vector3d base = 0.5 * (*ln + *rn);
      base.y() -= 0.03 * s;
      out->push_back(Cone(j, base, 0.056 * s, *skullbase, 0.05 * s, o.skin_albedo));
    }
  }
  // Head: ear to ear, chin to crown, bridge of the nose to the back of the skull.
  {
    const auto lt = L.Site("l_tragion"), rt = L.Site("r_tragion"), chin = L.Site("supramenton"),
               crown = L.Site("skull_tip"), nose = L.Site("sellion"), back = L.Site("nuchale");
    const int j = CarryingJoint(sk, "skull");
    if (lt && rt && chin && crown && nose && back && j >= 0) {
      const Eigen::Vector3d c(0.5 * (lt->x() + rt->x()), 0.5 * (chin->y() + crown->y()), 0.5 * (nose->z() + back->z()));
      const Eigen::Vector3d r(0.5 * (lt->x() - rt->x()) + 0.005 * scale(j), 0.5 * (crown->y() - chin->y()),
                              0.5 * (nose->z() - back->z()));
      out->push_back(Ellipsoid(j, c, I, r.cwiseAbs(), o.skin_albedo));
    }
  }
}

// Round cones along the bones of every segment that no recipe covered: to each child's centre, or
// for a segment without children to its farthest site.
void AddBones(const hanim::Body& body, const BodySurfaceOptions& o, std::vector<bool> covered,
              std::vector<Solid>* out) {
  const hanim::Skeleton& sk = body.skeleton();
  for (int j = 0; j < body.num_joints(); ++j) {
    if (covered[j]) continue;
    if (sk.joints()[j].parent < 0 && sk.loa() > 0) continue;  // the root's segment lies inside the pelvis
    std::vector<Eigen::Vector3d> ends;
    for (int c : sk.Children(j)) ends.push_back(body.center(c));
    if (ends.empty()) {
      double best = 0;
      for (int s : sk.SitesOf(j)) {
        const double d = (body.site(s) - body.center(j)).norm();
        if (d > best) {
          best = d;
          ends.assign(1, body.site(s));
        }
      }
    }
    for (const Eigen::Vector3d& e : ends) {
      const double length = (e - body.center(j)).norm();
      if (length < 1e-4) continue;
      const double r = std::clamp(0.16 * length, 0.006, 0.05);
      out->push_back(Cone(j, body.center(j), r, e, 0.8 * r, o.shirt_albedo));
    }
  }
}

// Points of a tag's printed square, pushed `clearance` into the skin along the tag's normal.
std::vector<Eigen::Vector3d> FootprintPoints(const TagFootprint& t, double clearance) {
  constexpr int kGrid = 9;
  std::vector<Eigen::Vector3d> out;
  for (int i = 0; i < kGrid; ++i) {
    for (int k = 0; k < kGrid; ++k) {
      const double x = t.half_extent * (2.0 * i / (kGrid - 1) - 1);
      const double y = t.half_extent * (2.0 * k / (kGrid - 1) - 1);
      out.push_back(t.T_rest_tag * Eigen::Vector3d(x, y, -clearance));
    }
  }
  return out;
}

// The factor (<= 1) by which a round cone's radii must shrink to put p outside: found by
// bisection, as the distance grows monotonically as the radii shrink.
double ConeShrink(const Solid& s, const Eigen::Vector3d& p) {
  if (RoundConeDistance(p, s.a, s.b, s.ra, s.rb) >= 0) return 1;
  double lo = 0, hi = 1;
  for (int it = 0; it < 50; ++it) {
    const double mid = 0.5 * (lo + hi);
    if (RoundConeDistance(p, s.a, s.b, mid * s.ra, mid * s.rb) >= 0)
      lo = mid;
    else
      hi = mid;
  }
  return lo;
}

// New semi-axes that put p on the ellipsoid, changing as little as possible: the semi-axis
// closest to the tag's normal (the skin under a tag is flat across it, so it is the depth there
// that is too large), or all of them alike when that one alone is not enough.
Eigen::Vector3d EllipsoidShrink(const Solid& s, const Eigen::Vector3d& p, const Eigen::Vector3d& normal) {
  const Eigen::Vector3d local = s.axes.transpose() * (p - s.center);
  const Eigen::Vector3d q = local.cwiseQuotient(s.radii).cwiseAbs2();
  const double level = q.sum();
  if (level >= 1) return s.radii;
  int i = 0;
  (s.axes.transpose() * normal).cwiseAbs().maxCoeff(&i);
  Eigen::Vector3d r = s.radii;
  const double rest = level - q[i];
  if (rest < 0.9) {
    r[i] = std::abs(local[i]) / std::sqrt(1 - rest) * (1 - 1e-9);
  } else {
    r *= std::sqrt(level) * (1 - 1e-9);
  }
  return r;
}

// Shrinks the solids under the tags, never below min_fraction of their size (what the tags of
// the solid's own segment still need beyond that, LiftTags provides).
// Tags of neighbouring segments (parent or child) count too: a tag near a joint must not sink into
// the next segment's solid at rest. Tags of other segments that touch at rest (a hand on the
// thigh) do not: in that pose the body covers them.
void FitToTags(const hanim::Skeleton& skeleton, const std::vector<TagFootprint>& tags, const BodySurfaceOptions& o,
               std::vector<Solid>* solids) {
  std::vector<std::vector<Eigen::Vector3d>> points;
  for (const TagFootprint& t : tags) points.push_back(FootprintPoints(t, o.clearance));
  const auto parent = [&](int j) { return skeleton.joints()[j].parent; };
  for (Solid& s : *solids) {
    const Solid nominal = s;
    for (size_t t = 0; t < tags.size(); ++t) {
      const Eigen::Vector3d normal = tags[t].T_rest_tag.rotation * Eigen::Vector3d::UnitZ();
      const bool own = tags[t].joint == s.joint;
      if (!own && parent(tags[t].joint) != s.joint && parent(s.joint) != tags[t].joint) continue;
      for (const Eigen::Vector3d& p : points[t]) {
        if (s.kind == Solid::Kind::kRoundCone) {
          double k = ConeShrink(s, p);
          if (k >= 1) continue;
          const double floor = o.min_fraction * nominal.ra / s.ra;  // the factor that reaches the floor
          if (k < floor) {
            if (!own) continue;  // a tag a real body would cover
            k = std::min(1.0, floor);
          }
          s.ra *= k;
          s.rb *= k;
        } else {
          Eigen::Vector3d r = EllipsoidShrink(s, p, normal);
          if (r == s.radii) continue;
          const Eigen::Vector3d floor = o.min_fraction * nominal.radii;
          if ((r.array() < floor.array()).any()) {
            if (!own) continue;
            r = r.cwiseMax(floor);
          }
          s.radii = r;
        }
      }
    }
  }
}

}  // namespace

std::vector<double> LiftTags(const std::vector<Solid>& solids, const std::vector<TagFootprint>& tags,
                             const BodySurfaceOptions& options) {
  std::vector<double> lifts(tags.size(), 0.0);
  for (size_t t = 0; t < tags.size(); ++t) {
    const std::vector<Eigen::Vector3d> points = FootprintPoints(tags[t], options.clearance);
    const Eigen::Vector3d normal = tags[t].T_rest_tag.rotation * Eigen::Vector3d::UnitZ();
    const auto clear = [&](double lift) {
      for (const Solid& s : solids) {
        if (s.joint != tags[t].joint) continue;
        for (const Eigen::Vector3d& p : points) {
          if (SolidDistance(s, p + lift * normal) < 0) return false;
        }
      }
      return true;
    };
    if (clear(0)) continue;
    double lo = 0, hi = 0.01;
    while (!clear(hi) && hi < 1) hi *= 2;
    for (int it = 0; it < 40; ++it) {
      const double mid = 0.5 * (lo + hi);
      if (clear(mid))
        hi = mid;
      else
        lo = mid;
    }
    lifts[t] = hi;
  }
  return lifts;
}

double SolidDistance(const Solid& s, const Eigen::Vector3d& p) {
  if (s.kind == Solid::Kind::kRoundCone) return RoundConeDistance(p, s.a, s.b, s.ra, s.rb);
  // (level^(1/2) - 1) * smallest radius: negative inside, zero on the surface, within a factor of
  // the true distance elsewhere; enough for the tests that use it.
  return (std::sqrt(EllipsoidLevel(p, s.center, s.axes, s.radii)) - 1) * s.radii.minCoeff();
}

std::vector<Solid> MakeBodySurface(const hanim::Body& body, const std::vector<TagFootprint>& tags,
                                   const BodySurfaceOptions& options) {
  std::vector<Solid> solids;
  const Landmarks landmarks(body);
  AddTrunkAndHead(body, landmarks, options, &solids);
  AddLimbs(body, landmarks, options, "l", &solids);
  AddLimbs(body, landmarks, options, "r", &solids);
  std::vector<bool> covered(body.num_joints(), false);
  for (const Solid& s : solids) covered[s.joint] = true;
  AddBones(body, options, covered, &solids);
  FitToTags(body.skeleton(), tags, options, &solids);
  return solids;
}

}  // namespace hanimcap::synth
