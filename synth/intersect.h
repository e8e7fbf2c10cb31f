// Ray intersections and distances for the solids the body surface is made of: round cones (two
// spheres and the cone tangent to both; a capsule when the radii are equal) and ellipsoids. Rays
// are o + t d with a unit d; a miss is +infinity. Only hits with t > 0 count: the camera is never
// inside the body.
#pragma once

#include <limits>

#include <Eigen/Core>

namespace hanimcap::synth {

constexpr double kMiss = std::numeric_limits<double>::infinity();

// The round cone around the segment a-b with radius ra at a and rb at b. Sets *normal (outward,
// unit) at the hit when not null.
double IntersectRoundCone(const Eigen::Vector3d& o, const Eigen::Vector3d& d, const Eigen::Vector3d& a,
                          const Eigen::Vector3d& b, double ra, double rb, Eigen::Vector3d* normal);

// Signed distance from p to that round cone's surface (negative inside).
double RoundConeDistance(const Eigen::Vector3d& p, const Eigen::Vector3d& a, const Eigen::Vector3d& b, double ra,
                         double rb);

// The ellipsoid with centre c, principal axes the columns of the rotation `axes`, semi-axes `radii`.
double IntersectEllipsoid(const Eigen::Vector3d& o, const Eigen::Vector3d& d, const Eigen::Vector3d& c,
                          const Eigen::Matrix3d& axes, const Eigen::Vector3d& radii, Eigen::Vector3d* normal);

// sum ((p - c) . axis_i / radius_i)^2: below 1 inside, 1 on the surface.
double EllipsoidLevel(const Eigen::Vector3d& p, const Eigen::Vector3d& c, const Eigen::Matrix3d& axes,
                      const Eigen::Vector3d& radii);

}  // namespace hanimcap::synth
