#include "capture/tag_code.h"

#include <bit>
#include <cmath>
#include <cstdint>
#include <map>
#include <mutex>
#include <stdexcept>
#include <string>
#include <vector>

#include <Eigen/Cholesky>

extern "C" {
#include <apriltag/apriltag.h>
}

#include "capture/apriltag_family.h"

namespace hanimcap::capture {
namespace {

using Vec2 = Eigen::Vector2d;

// A family's codes with the sample positions of its cells in the unit square of the black square:
// (0, 0) its bottom-left corner as printed (the tag's first corner), (1, 1) the top-right.
struct Family {
  const apriltag_family_t* tf = nullptr;
  std::vector<Vec2> bits;        // data bit i, most significant first as in apriltag's codes
  std::vector<Vec2> dark_ring;   // cells of the ring that is black (border cells)
  std::vector<Vec2> light_ring;  // cells of the ring that is white
};

Family MakeFamily(const apriltag_family_t& tf) {
  Family f;
  f.tf = &tf;
  const double w = tf.width_at_border;
  // Cell (column, row) of apriltag's layout: columns from the black square's left edge, rows from
  // its top as printed (bit_x and bit_y run outside the square for the Standard families, stored as
  // wrapped uint32); its centre in the unit square with +y up.
  const auto cell = [w](int column, int row) { return Vec2((column + 0.5) / w, 1 - (row + 0.5) / w); };
  for (uint32_t i = 0; i < tf.nbits; ++i) {
    f.bits.push_back(cell(static_cast<int32_t>(tf.bit_x[i]), static_cast<int32_t>(tf.bit_y[i])));
  }
  // The rings just inside and just outside the square's edge: black and white (apriltag's
  // "reversed border", white inside black, swaps them).
  const int n = tf.width_at_border;
  for (int ring = 0; ring < 2; ++ring) {
    const int lo = ring == 0 ? 0 : -1, hi = ring == 0 ? n - 1 : n;
    std::vector<Vec2>& out = (ring == 0) != tf.reversed_border ? f.dark_ring : f.light_ring;
    for (int i = lo; i < hi; ++i) {
      out.push_back(cell(i, lo));
      out.push_back(cell(hi, i));
      out.push_back(cell(hi - (i - lo), hi));
      out.push_back(cell(lo, hi - (i - lo)));
    }
  }
  return f;
}

// Made on first use of each family, by whichever thread gets there first.
const Family& FindFamily(const std::string& name) {
  static std::mutex mutex;
  static std::map<std::string, Family> families;
  const std::lock_guard<std::mutex> lock(mutex);
  auto it = families.find(name);
  if (it == families.end()) it = families.emplace(name, MakeFamily(SharedApriltagFamily(name))).first;
  return it->second;
}

// Bilinear sample at `uv`; false outside the image.
bool Sample(const cv::Mat& gray, const SquareToQuad& map, const Vec2& uv, double* value) {
  const Vec2 p = map(uv);
  if (!(p.x() >= 0 && p.y() >= 0 && p.x() < gray.cols - 1 && p.y() < gray.rows - 1)) return false;
  const int x0 = static_cast<int>(p.x()), y0 = static_cast<int>(p.y());
  const double fx = p.x() - x0, fy = p.y() - y0;
  const uint8_t* r0 = gray.ptr<uint8_t>(y0) + x0;
  const uint8_t* r1 = r0 + gray.step[0];
  *value = (1 - fy) * ((1 - fx) * r0[0] + fx * r0[1]) + fy * ((1 - fx) * r1[0] + fx * r1[1]);
  return true;
}

// A level that may vary linearly over the tag (shading): least squares plane through the ring's
// samples, in unit-square coordinates.
bool FitLevel(const cv::Mat& gray, const SquareToQuad& map, const std::vector<Vec2>& ring, Eigen::Vector3d* plane) {
  Eigen::Matrix3d ata = Eigen::Matrix3d::Zero();
  Eigen::Vector3d atv = Eigen::Vector3d::Zero();
  for (const Vec2& uv : ring) {
    double v;
    if (!Sample(gray, map, uv, &v)) return false;
    const Eigen::Vector3d row(1, uv.x() - 0.5, uv.y() - 0.5);
    ata += row * row.transpose();
    atv += v * row;
  }
  *plane = ata.ldlt().solve(atv);
  return plane->allFinite();
}

}  // namespace

SquareToQuad::SquareToQuad(const std::array<Eigen::Vector2d, 4>& q) {
  const double sx = q[0].x() - q[1].x() + q[2].x() - q[3].x();
  const double sy = q[0].y() - q[1].y() + q[2].y() - q[3].y();
  const double dx1 = q[1].x() - q[2].x(), dx2 = q[3].x() - q[2].x();
  const double dy1 = q[1].y() - q[2].y(), dy2 = q[3].y() - q[2].y();
  const double den = dx1 * dy2 - dx2 * dy1;
  g = (sx * dy2 - dx2 * sy) / den;
  h = (dx1 * sy - sx * dy1) / den;
  a = q[1].x() - q[0].x() + g * q[1].x();
  b = q[3].x() - q[0].x() + h * q[3].x();
  c = q[0].x();
  d = q[1].y() - q[0].y() + g * q[1].y();
  e = q[3].y() - q[0].y() + h * q[3].y();
  f = q[0].y();
}

CodeCheck CheckTagCode(const cv::Mat& gray, const std::array<Eigen::Vector2d, 4>& corners, const std::string& family,
                       int id) {
  const Family& fam = FindFamily(family);
  if (id < 0 || static_cast<uint32_t>(id) >= fam.tf->ncodes) {
    throw std::invalid_argument("CheckTagCode: " + family + " has ids 0-" + std::to_string(fam.tf->ncodes - 1) +
                                ", not " + std::to_string(id));
  }
  CodeCheck check;
  if (gray.empty() || gray.type() != CV_8UC1) return check;
  for (const Vec2& c : corners) {
    if (!c.allFinite()) return check;
  }
  const SquareToQuad map(corners);
  if (!std::isfinite(map.g) || !std::isfinite(map.h)) return check;
  Eigen::Vector3d dark, light;
  if (!FitLevel(gray, map, fam.dark_ring, &dark) || !FitLevel(gray, map, fam.light_ring, &light)) return check;
  if (light(0) - dark(0) < 1) return check;  // no contrast, or not a tag at all

  const uint64_t code = fam.tf->codes[id];
  const int nbits = static_cast<int>(fam.tf->nbits);
  uint64_t read = 0;
  double margin = 0;
  for (int i = 0; i < nbits; ++i) {
    const Vec2& uv = fam.bits[i];
    double v;
    if (!Sample(gray, map, uv, &v)) return check;
    const Eigen::Vector3d row(1, uv.x() - 0.5, uv.y() - 0.5);
    const double threshold = 0.5 * (dark.dot(row) + light.dot(row));
    if (v > threshold) read |= uint64_t{1} << (nbits - 1 - i);
    margin += std::abs(v - threshold);
  }
  check.hamming = std::popcount(read ^ code);
  check.margin = margin / nbits;
  return check;
}

}  // namespace hanimcap::capture
