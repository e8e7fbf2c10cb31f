#include "synth/room.h"

#include <algorithm>
#include <cmath>

#include "synth/random.h"
#include "synth/value_noise.h"

namespace hanimcap::synth {
namespace {

constexpr uint32_t kFloor = 1, kCeiling = 2, kWall = 3;

uint32_t Region(uint32_t surface, uint32_t sub) { return (surface << 24) | (sub & 0xffffff); }

}  // namespace

Room MakeRoom(const RoomOptions& options, const calib::Rig& rig, uint64_t seed, const Lighting& lighting) {
  Room room;
  room.options = options;
  room.seed = seed;
  room.lighting = lighting;
  room.half_size = options.half_size;
  room.height = options.height;
  for (const calib::RigCamera& c : rig.cameras) {
    const Eigen::Vector3d p = c.T_world_cam.translation();
    room.half_size = std::max({room.half_size, std::abs(p.x()) + 0.5, std::abs(p.z()) + 0.5});
    room.height = std::max(room.height, p.y() + 0.5);
  }
  Rng rng = MakeRng(seed, Stream::kBackground);
  for (int wall = 0; wall < 4; ++wall) {
    for (int k = 0; k < options.pictures_per_wall; ++k) {
      Picture p;
      p.wall = wall;
      const bool door = k == 0 && wall == 1;
      const double w = door ? 0.9 : Uniform(rng, 0.4, 1.4);
      const double h = door ? 2.05 : Uniform(rng, 0.3, 1.0);
      const double centre = Uniform(rng, -room.half_size + 0.8, room.half_size - 0.8);
      const double bottom = door ? 0.0 : Uniform(rng, 0.6, std::max(0.7, 2.2 - h));
      p.u0 = centre - w / 2;
      p.u1 = centre + w / 2;
      p.v0 = bottom;
      p.v1 = bottom + h;
      p.albedo = door ? 0.45 : Uniform(rng, 0.1, 0.85);
      room.pictures.push_back(p);
    }
  }
  return room;
}

RoomSample TraceRoom(const Room& room, const Eigen::Vector3d& o, const Eigen::Vector3d& d, bool shade) {
  const double h = room.half_size;
  // The nearest of the six inner faces in front of the ray.
  double t = std::numeric_limits<double>::infinity();
  int face = -1;
  const auto consider = [&](double tf, int f) {
    if (tf > 0 && tf < t) {
      t = tf;
      face = f;
    }
  };
  if (d.y() < 0) consider(-o.y() / d.y(), 4);
  if (d.y() > 0) consider((room.height - o.y()) / d.y(), 5);
  if (d.x() > 0) consider((h - o.x()) / d.x(), 0);
  if (d.x() < 0) consider((-h - o.x()) / d.x(), 1);
  if (d.z() > 0) consider((h - o.z()) / d.z(), 2);
  if (d.z() < 0) consider((-h - o.z()) / d.z(), 3);
  RoomSample s;
  if (face < 0) return s;
  const Eigen::Vector3d p = o + t * d;
  const RoomOptions& opt = room.options;
  const uint64_t seed = StreamSeed(room.seed, Stream::kBackground, 1 + face);
  FractalNoiseOptions fine;
  fine.period = 0.8;
  fine.octaves = 5;
  double albedo = 0;
  Eigen::Vector3d normal;
  if (face == 4) {  // floor: tiles, each its own shade, grout between them, noise across
    normal = Eigen::Vector3d::UnitY();
    const double tx = p.x() / opt.floor_tile, tz = p.z() / opt.floor_tile;
    const double ix = std::floor(tx), iz = std::floor(tz);
    const double gx = (tx - ix) * opt.floor_tile, gz = (tz - iz) * opt.floor_tile;
    const bool grout = gx < opt.grout_width || gz < opt.grout_width;
    s.region = grout ? Region(kFloor, 0xffffff)
                     : Region(kFloor, (uint32_t(int64_t(ix) & 0xfff) << 12) | uint32_t(int64_t(iz) & 0xfff));
    if (!shade) return s;
    const double tile_shade = 0.85 + 0.3 * ValueNoise(seed ^ 0x5bd1e995, ix * 7.31, iz * 3.77);
    albedo = grout ? 0.6 * opt.floor_albedo : opt.floor_albedo * tile_shade;
    albedo *= 1 + opt.texture_contrast * (FractalNoise(seed, p.x(), p.z(), fine) - 0.5) * 2;
  } else if (face == 5) {
    normal = -Eigen::Vector3d::UnitY();
    s.region = Region(kCeiling, 0);
    if (!shade) return s;
    albedo = opt.ceiling_albedo * (1 + 0.5 * opt.texture_contrast * (FractalNoise(seed, p.x(), p.z(), fine) - 0.5));
  } else {
    // Walls: u along the wall, v up. Skirting board at the bottom, pictures, plaster noise.
    const double u = face <= 1 ? p.z() : p.x();
    const double v = p.y();
    const Eigen::Vector3d inward[4] = {-Eigen::Vector3d::UnitX(), Eigen::Vector3d::UnitX(), -Eigen::Vector3d::UnitZ(),
                                       Eigen::Vector3d::UnitZ()};
    normal = inward[face];
    albedo = opt.wall_albedo;
    uint32_t sub = 0;
    if (v < 0.1) {
      albedo = 0.25;
      sub = 1;
    }
    for (size_t k = 0; k < room.pictures.size(); ++k) {
      const Picture& pic = room.pictures[k];
      if (pic.wall == face && u >= pic.u0 && u < pic.u1 && v >= pic.v0 && v < pic.v1) {
        albedo = pic.albedo;
        sub = 2 + static_cast<uint32_t>(k);
      }
    }
    s.region = Region(kWall + face, sub);
    if (!shade) return s;
    albedo *= 1 + opt.texture_contrast * (FractalNoise(seed, u, v, fine) - 0.5) * 2;
  }
  s.radiance = static_cast<float>(room.lighting.Shade(std::clamp(albedo, 0.0, 1.0), normal));
  return s;
}

}  // namespace hanimcap::synth
