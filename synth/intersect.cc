#include "synth/intersect.h"

#include <algorithm>
#include <cmath>

namespace hanimcap::synth {
namespace {

double IntersectSphere(const Eigen::Vector3d& o, const Eigen::Vector3d& d, const Eigen::Vector3d& c, double r,
                       Eigen::Vector3d* normal) {
  const Eigen::Vector3d oc = o - c;
  const double b = oc.dot(d);
  const double h = b * b - (oc.squaredNorm() - r * r);
  if (h < 0) return kMiss;
  const double s = std::sqrt(h);
  double t = -b - s;
  if (t <= 0) t = -b + s;
  if (t <= 0) return kMiss;
  if (normal) *normal = (oc + t * d) / r;
  return t;
}

}  // namespace

// The closed form of I. Quilez ("rounded cone" intersection): the cone tangent to both spheres is
// a quadric in the ray parameter, valid between its tangent circles; outside them the hit is on
// one of the spheres.
double IntersectRoundCone(const Eigen::Vector3d& o, const Eigen::Vector3d& d, const Eigen::Vector3d& a,
                          const Eigen::Vector3d& b, double ra, double rb, Eigen::Vector3d* normal) {
  const Eigen::Vector3d ba = b - a;
  const Eigen::Vector3d oa = o - a;
  const Eigen::Vector3d ob = o - b;
  const double rr = ra - rb;
  const double m0 = ba.dot(ba);
  // One sphere inside the other: the solid is the larger sphere.
  if (m0 <= rr * rr) return ra >= rb ? IntersectSphere(o, d, a, ra, normal) : IntersectSphere(o, d, b, rb, normal);
  const double m1 = ba.dot(oa);
  const double m2 = ba.dot(d);
  const double m3 = d.dot(oa);
  const double m5 = oa.dot(oa);
  const double m6 = ob.dot(d);
  const double m7 = ob.dot(ob);

  const double d2 = m0 - rr * rr;
  const double k2 = d2 - m2 * m2;
  const double k1 = d2 * m3 - m1 * m2 + m2 * rr * ra;
  const double k0 = d2 * m5 - m1 * m1 + m1 * rr * ra * 2 - m0 * ra * ra;
  const double h = k1 * k1 - k0 * k2;
  if (h < 0) return kMiss;
  if (k2 != 0) {
    const double t = (-std::sqrt(h) - k1) / k2;
    const double y = m1 - ra * rr + t * m2;
    if (t > 0 && y > 0 && y < d2) {
      if (normal) *normal = (d2 * (oa + t * d) - ba * y).normalized();
      return t;
    }
  }
  // The caps: the nearer of the two sphere hits.
  const double h1 = m3 * m3 - m5 + ra * ra;
  const double h2 = m6 * m6 - m7 + rb * rb;
  double best = kMiss;
  if (h1 > 0) {
    const double t = -m3 - std::sqrt(h1);
    if (t > 0) {
      best = t;
      if (normal) *normal = (oa + t * d) / ra;
    }
  }
  if (h2 > 0) {
    const double t = -m6 - std::sqrt(h2);
    if (t > 0 && t < best) {
      best = t;
      if (normal) *normal = (ob + t * d) / rb;
    }
  }
  return best;
}

// I. Quilez's exact round cone distance.
double RoundConeDistance(const Eigen::Vector3d& p, const Eigen::Vector3d& a, const Eigen::Vector3d& b, double ra,
                         double rb) {
  const Eigen::Vector3d ba = b - a;
  const double l2 = ba.dot(ba);
  const double rr = ra - rb;
  if (l2 <= rr * rr) return ra >= rb ? (p - a).norm() - ra : (p - b).norm() - rb;
  const double a2 = l2 - rr * rr;
  const double il2 = 1.0 / l2;
  const Eigen::Vector3d pa = p - a;
  const double y = pa.dot(ba);
  const double z = y - l2;
  const double x2 = (pa * l2 - ba * y).squaredNorm();
  const double y2 = y * y * l2;
  const double z2 = z * z * l2;
  const double k = (rr > 0 ? 1 : rr < 0 ? -1 : 0) * rr * rr * x2;
  if ((z > 0 ? 1 : z < 0 ? -1 : 0) * a2 * z2 > k) return std::sqrt(x2 + z2) * il2 - rb;
  if ((y > 0 ? 1 : y < 0 ? -1 : 0) * a2 * y2 < k) return std::sqrt(x2 + y2) * il2 - ra;
  return (std::sqrt(x2 * a2 * il2) + y * rr) * il2 - ra;
}

double IntersectEllipsoid(const Eigen::Vector3d& o, const Eigen::Vector3d& d, const Eigen::Vector3d& c,
                          const Eigen::Matrix3d& axes, const Eigen::Vector3d& radii, Eigen::Vector3d* normal) {
  // In the ellipsoid's frame scaled to the unit sphere.
  const Eigen::Vector3d oc = (axes.transpose() * (o - c)).cwiseQuotient(radii);
  const Eigen::Vector3d dd = (axes.transpose() * d).cwiseQuotient(radii);
  const double A = dd.dot(dd);
  const double B = oc.dot(dd);
  const double C = oc.dot(oc) - 1;
  const double h = B * B - A * C;
  if (h < 0) return kMiss;
  const double s = std::sqrt(h);
  double t = (-B - s) / A;
  if (t <= 0) t = (-B + s) / A;
  if (t <= 0) return kMiss;
  if (normal) {
    const Eigen::Vector3d q = oc + t * dd;  // on the unit sphere
    *normal = (axes * q.cwiseQuotient(radii)).normalized();
  }
  return t;
}

double EllipsoidLevel(const Eigen::Vector3d& p, const Eigen::Vector3d& c, const Eigen::Matrix3d& axes,
                      const Eigen::Vector3d& radii) {
  return (axes.transpose() * (p - c)).cwiseQuotient(radii).squaredNorm();
}

}  // namespace hanimcap::synth
