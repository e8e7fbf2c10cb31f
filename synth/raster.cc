#include "synth/raster.h"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <optional>
#include <stdexcept>

#include "util/option_check.h"

namespace hanimcap::synth {
namespace {

// 0 for "nothing but the room", else object + 1 and the region within it.
uint32_t RegionId(const Hit& hit) { return hit.object < 0 ? 0 : (uint32_t(hit.object + 1) << 20) | hit.region; }

// Grows `all` to hold `box`.
void Grow(const NormBox& box, NormBox* all) {
  all->x0 = std::min(all->x0, box.x0), all->y0 = std::min(all->y0, box.y0);
  all->x1 = std::max(all->x1, box.x1), all->y1 = std::max(all->y1, box.y1);
}

// The whole figure's bounds: most tiles are far from it.
NormBox SceneBounds(const CameraScene& scene) {
  NormBox all = NormBox::Empty();
  for (const SolidView& s : scene.solids) Grow(s.box, &all);
  for (const TagView& t : scene.tags) Grow(t.box, &all);
  for (const CardView& c : scene.cards) Grow(c.box, &all);
  return all;
}

// The objects (solids, then tags, then cards, numbered in that order) whose bounds overlap `tile`.
void TileObjects(const CameraScene& scene, const NormBox& tile, std::vector<int>* objects) {
  const int num_solids = static_cast<int>(scene.solids.size());
  const int num_tags = static_cast<int>(scene.tags.size());
  objects->clear();
  for (int k = 0; k < num_solids; ++k) {
    if (scene.solids[k].box.Overlaps(tile)) objects->push_back(k);
  }
  for (int k = 0; k < num_tags; ++k) {
    if (scene.tags[k].box.Overlaps(tile)) objects->push_back(num_solids + k);
  }
  for (int k = 0; k < static_cast<int>(scene.cards.size()); ++k) {
    if (scene.cards[k].box.Overlaps(tile)) objects->push_back(num_solids + num_tags + k);
  }
}

// A pixel inside one tag, across its cells (most of the pixels that need samples): only that tag's
// plane needs tracing, and its face has two shades. `bg`: the room behind it.
float ShadeInsideTag(const RayMap& map, const CameraScene& scene, const std::vector<Eigen::Vector2d>& samples, int tag,
                     int x, int y, float bg) {
  const Hit probe = Trace(scene, InterpolateRay(map, x, y, 0.5, 0.5).normalized(), &tag, 1);
  int white = 0, hits = 0;
  for (const Eigen::Vector2d& s : samples) {
    const Hit hit = Trace(scene, InterpolateRay(map, x, y, s.x(), s.y()), &tag, 1);
    hits += hit.object >= 0;
    white += hit.object >= 0 && hit.white;
  }
  Hit shade = probe;
  shade.object = tag;
  shade.white = true;
  const double w = Shade(scene, shade);
  shade.white = false;
  const double b = Shade(scene, shade);
  return static_cast<float>((w * white + b * (hits - white) + bg * (int(samples.size()) - hits)) / samples.size());
}

// A pixel an edge crosses: the mean of its samples over `objects` and the room (`bg`).
float ShadeSampled(const RayMap& map, const CameraScene& scene, const std::vector<Eigen::Vector2d>& samples,
                   const std::vector<int>& objects, int x, int y, float bg) {
  const int n = static_cast<int>(objects.size());
  double sum = 0;
  for (const Eigen::Vector2d& s : samples) {
    const Hit hit = Trace(scene, InterpolateRay(map, x, y, s.x(), s.y()).normalized(), objects.data(), n);
    sum += hit.object < 0 ? bg : Shade(scene, hit);
  }
  return static_cast<float>(sum / samples.size());
}

// Pixel (x, y) from the regions its corners see (c0: its top corners, c1: its bottom ones): shaded
// once at its centre where they agree, else sampled; nullopt where all four see only the room.
std::optional<float> ShadePixel(const RayMap& map, const CameraScene& scene,
                                const std::vector<Eigen::Vector2d>& samples, const std::vector<int>& objects, int x,
                                int y, const uint32_t* c0, const uint32_t* c1, float bg) {
  const int num_solids = static_cast<int>(scene.solids.size());
  const int num_tags = static_cast<int>(scene.tags.size());
  if (c0[0] == c0[1] && c0[0] == c1[0] && c0[0] == c1[1]) {
    if (c0[0] == 0) return std::nullopt;
    const Hit hit = Trace(scene, InterpolateRay(map, x, y, 0.5, 0.5).normalized(), objects.data(),
                          static_cast<int>(objects.size()));
    return hit.object < 0 ? bg : Shade(scene, hit);
  }
  if ((c0[0] >> 20) == (c0[1] >> 20) && (c0[0] >> 20) == (c1[0] >> 20) && (c0[0] >> 20) == (c1[1] >> 20) &&
      int(c0[0] >> 20) - 1 >= num_solids && int(c0[0] >> 20) - 1 < num_solids + num_tags) {
    return ShadeInsideTag(map, scene, samples, int(c0[0] >> 20) - 1, x, y, bg);
  }
  return ShadeSampled(map, scene, samples, objects, x, y, bg);
}

// Tile (tx, ty) of `image` where `objects` (those whose bounds overlap it) cover it.
void RenderTile(const RayMap& map, const std::vector<float>& background, const CameraScene& scene,
                const std::vector<Eigen::Vector2d>& samples, const std::vector<int>& objects, int tx, int ty,
                std::vector<float>* image) {
  const int W = map.width, H = map.height, T = RayMap::kTile;
  const int n = static_cast<int>(objects.size());
  const int x0 = tx * T, y0 = ty * T;
  const int x1 = std::min(W, x0 + T), y1 = std::min(H, y0 + T);
  const int cw = x1 - x0 + 1;
  uint32_t ids[(T + 1) * (T + 1)];
  bool any = false;
  for (int j = y0; j <= y1; ++j) {
    for (int i = x0; i <= x1; ++i) {
      const Eigen::Vector3f& r = map.Corner(i, j);
      const uint32_t id = std::isfinite(r.x()) ? RegionId(Trace(scene, r.cast<double>(), objects.data(), n)) : 0;
      ids[(j - y0) * cw + (i - x0)] = id;
      any = any || id != 0;
    }
  }
  // Nothing at any corner: the objects at most graze the tile between its corners, and a
  // sub-pixel sliver is not worth supersampling every pixel for.
  if (!any) return;
  for (int y = y0; y < y1; ++y) {
    for (int x = x0; x < x1; ++x) {
      const uint32_t* c0 = &ids[(y - y0) * cw + (x - x0)];
      const std::optional<float> value =
          ShadePixel(map, scene, samples, objects, x, y, c0, c0 + cw, background[static_cast<size_t>(y) * W + x]);
      if (value) (*image)[static_cast<size_t>(y) * W + x] = *value;
    }
  }
}

}  // namespace

void RasterOptions::Check() const {
  util::CheckOption(edge_samples >= 1, "RasterOptions::edge_samples", edge_samples, "must be at least 1");
}

std::vector<Eigen::Vector2d> PixelSamples(int n) {
  if (n < 1) throw std::invalid_argument("need at least one sample per pixel");
  // Generator g: sample k at ((k + 0.5) / n, frac(k g / n) + 0.5 / n). g coprime to n keeps one
  // sample per row and column; the best g maximises the smallest distance between samples
  // (measured on the torus, as neighbouring pixels repeat the pattern).
  int best_g = 1;
  double best_d = -1;
  for (int g = 1; g < n; ++g) {
    if (std::gcd(g, n) != 1) continue;
    double dmin = 1e9;
    for (int k = 1; k < n; ++k) {
      double dx = double(k) / n, dy = double((k * g) % n) / n;
      dx = std::min(dx, 1 - dx);
      dy = std::min(dy, 1 - dy);
      dmin = std::min(dmin, dx * dx + dy * dy);
    }
    if (dmin > best_d + 1e-12) {
      best_d = dmin;
      best_g = g;
    }
  }
  std::vector<Eigen::Vector2d> out(n);
  for (int k = 0; k < n; ++k) out[k] = {(k + 0.5) / n, ((k * best_g) % n + 0.5) / n};
  return out;
}

std::vector<float> RenderRoom(const RayMap& map, const calib::RigCamera& camera, const Room& room,
                              const RasterOptions& options) {
  const int W = map.width, H = map.height;
  const Eigen::Matrix3d R = camera.T_world_cam.rotation();
  const Eigen::Vector3d o = camera.T_world_cam.translation();
  const auto trace = [&](const Eigen::Vector3d& ray_cam, bool shade = true) {
    return TraceRoom(room, o, R * ray_cam, shade);
  };
  std::vector<uint32_t> corner_region(static_cast<size_t>(W + 1) * (H + 1), 0);
  for (int j = 0; j <= H; ++j) {
    for (int i = 0; i <= W; ++i) {
      const Eigen::Vector3f& r = map.Corner(i, j);
      corner_region[static_cast<size_t>(j) * (W + 1) + i] =
          std::isfinite(r.x()) ? trace(r.cast<double>(), false).region : 0;
    }
  }
  // The room's edges (grout, skirting, pictures) carry no truth: 16 samples are plenty there.
  const std::vector<Eigen::Vector2d> samples = PixelSamples(std::min(16, options.edge_samples));
  std::vector<float> image(static_cast<size_t>(W) * H, 0.0f);
  for (int y = 0; y < H; ++y) {
    for (int x = 0; x < W; ++x) {
      const uint32_t* row0 = &corner_region[static_cast<size_t>(y) * (W + 1) + x];
      const uint32_t* row1 = row0 + (W + 1);
      if (!std::isfinite(map.Corner(x, y).x()) || !std::isfinite(map.Corner(x + 1, y + 1).x()) ||
          !std::isfinite(map.Corner(x + 1, y).x()) || !std::isfinite(map.Corner(x, y + 1).x())) {
        continue;  // no ray: the lens shows nothing there
      }
      float value;
      if (row0[0] == row0[1] && row0[0] == row1[0] && row0[0] == row1[1]) {
        value = trace(InterpolateRay(map, x, y, 0.5, 0.5)).radiance;
      } else {
        double sum = 0;
        for (const Eigen::Vector2d& s : samples) sum += trace(InterpolateRay(map, x, y, s.x(), s.y())).radiance;
        value = static_cast<float>(sum / samples.size());
      }
      image[static_cast<size_t>(y) * W + x] = value;
    }
  }
  return image;
}

void RenderScene(const RayMap& map, const std::vector<float>& background, const CameraScene& scene,
                 const RasterOptions& options, std::vector<float>* image) {
  image->assign(background.begin(), background.end());
  const std::vector<Eigen::Vector2d> samples = PixelSamples(options.edge_samples);
  const NormBox all = SceneBounds(scene);
  std::vector<int> objects;
  objects.reserve(scene.num_objects());
  for (int ty = 0; ty < map.tiles_y; ++ty) {
    for (int tx = 0; tx < map.tiles_x; ++tx) {
      const NormBox& tile = map.tile_bounds[static_cast<size_t>(ty) * map.tiles_x + tx];
      if (!tile.Overlaps(all)) continue;
      TileObjects(scene, tile, &objects);
      if (!objects.empty()) RenderTile(map, background, scene, samples, objects, tx, ty, image);
    }
  }
}

}  // namespace hanimcap::synth
