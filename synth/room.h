// The room around the subject: floor, four walls and a ceiling with seeded procedural texture
// (tiles with grout on the floor, plaster noise, skirting, a few pictures and a door on the walls),
// so that the background has the detail and the straight edges a real room shows a detector.
#pragma once

#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "calib/rig.h"

namespace hanimcap::synth {

// How a surface is lit, shared by the room and the figure: a distant key light plus ambient light.
struct Lighting {
  Eigen::Vector3d to_light = Eigen::Vector3d(0.3, 1.0, 0.45).normalized();  // world frame
  double ambient = 0.45;
  double diffuse = 0.55;

  double Shade(double albedo, const Eigen::Vector3d& normal_world) const {
    const double c = normal_world.dot(to_light);
    return albedo * (ambient + diffuse * (c > 0 ? c : 0));
  }
};

struct RoomOptions {
  double half_size = 4.0;      // walls at x, z = +-half_size (grown to hold every camera), metres
  double height = 2.8;         // ceiling (raised above the highest camera), metres
  double floor_tile = 0.5;     // metres
  double grout_width = 0.008;  // metres
  double floor_albedo = 0.32;
  double wall_albedo = 0.62;
  double ceiling_albedo = 0.7;
  double texture_contrast = 0.3;  // relative amplitude of the noise on every surface
  int pictures_per_wall = 3;
};

struct Picture {                          // a rectangle on a wall: a picture, a poster, a door
  int wall = 0;                           // 0: x = +h, 1: x = -h, 2: z = +h, 3: z = -h
  double u0 = 0, u1 = 0, v0 = 0, v1 = 0;  // along the wall and up, metres
  double albedo = 0.5;
};

struct Room {
  RoomOptions options;
  double half_size = 0;
  double height = 0;
  uint64_t seed = 0;
  std::vector<Picture> pictures;
  Lighting lighting;
};

// Sizes the room to hold every camera of `rig` with 0.5 m to spare and draws its pictures.
Room MakeRoom(const RoomOptions& options, const calib::Rig& rig, uint64_t seed, const Lighting& lighting);

struct RoomSample {
  float radiance = 0;   // 1 = white paper facing the light
  uint32_t region = 0;  // which flat piece was hit (surface, tile, picture): for anti-aliasing
};

// What the ray from `origin` (inside the room) along `dir` sees. Without `shade` only the region
// (the texture is what costs).
RoomSample TraceRoom(const Room& room, const Eigen::Vector3d& origin, const Eigen::Vector3d& dir, bool shade = true);

}  // namespace hanimcap::synth
