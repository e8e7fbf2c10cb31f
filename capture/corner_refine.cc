#include "capture/corner_refine.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

#include <Eigen/LU>

#include "util/option_check.h"

namespace hanimcap::capture {
namespace {

using Vec2 = Eigen::Vector2d;
using Mat2 = Eigen::Matrix2d;

constexpr double kProfileStep = 0.5;        // px between the coarse profile's samples
constexpr double kMinCrossingSigma = 0.01;  // px, see FitEdge
// The fewest crossings a side's line is fitted through: the ~6 columns of a 10 px tag's side (less
// its ends) rarely all give one.
constexpr int kMinCrossings = 4;

// Bilinear interpolation; the caller keeps (x, y) within [0, cols - 1) x [0, rows - 1).
double Bilinear(const cv::Mat& gray, double x, double y) {
  const int x0 = static_cast<int>(x), y0 = static_cast<int>(y);
  const double fx = x - x0, fy = y - y0;
  const uint8_t* r0 = gray.ptr<uint8_t>(y0) + x0;
  const uint8_t* r1 = r0 + gray.step[0];
  return (1 - fy) * ((1 - fx) * r0[0] + fx * r0[1]) + fy * ((1 - fx) * r1[0] + fx * r1[1]);
}

bool InsideForBilinear(const cv::Mat& gray, const Vec2& p) {
  return p.x() >= 0 && p.y() >= 0 && p.x() < gray.cols - 1 && p.y() < gray.rows - 1;
}

// The Jacobian of one of a lens's maps at p, by central differences: the maps are smooth, and
// steps of 0.1 px leave a truncation error far below the corners' noise.
bool MapJacobian(const std::function<bool(const Vec2&, Vec2*)>& map, const Vec2& p, Mat2* jacobian) {
  constexpr double kStep = 0.1;
  for (int axis = 0; axis < 2; ++axis) {
    Vec2 plus, minus;
    if (!map(p + kStep * Vec2::Unit(axis), &plus) || !map(p - kStep * Vec2::Unit(axis), &minus)) return false;
    jacobian->col(axis) = (plus - minus) / (2 * kStep);
  }
  return true;
}

// One side of the quad, from corner p0 to corner p1, with the normal pointing out of the tag.
struct Side {
  Vec2 p0, p1, mid, along, normal;
  double length = 0;
};

Side MakeSide(const Vec2& p0, const Vec2& p1, const Vec2& centroid) {
  Side s;
  s.p0 = p0;
  s.p1 = p1;
  s.mid = 0.5 * (p0 + p1);
  s.length = (p1 - p0).norm();
  s.along = (p1 - p0) / s.length;
  s.normal = Vec2(s.along.y(), -s.along.x());
  if (s.normal.dot(s.mid - centroid) < 0) s.normal = -s.normal;
  return s;
}

// A fitted edge: the line through `point` with unit `normal`, and the covariance of (angle of the
// normal, offset along it) at `point`.
struct EdgeLine {
  Vec2 point, normal;
  Mat2 cov = Mat2::Zero();
  double contrast = 0;  // signed: positive when the outside is lighter, DN
  double rms = 0;       // of the crossings about the line, px
  int crossings = 0;
};

// Where the edge crosses one pixel column (or row): the centroid of the differences between
// neighbouring pixels along it, within `reach` of `centre`. For an area-sampled step edge blurred
// by any symmetric kernel the centroid of the whole difference sequence is exactly the crossing
// (the pixel's unit extent along the column makes the sampled differences reproduce the first
// moment); the window is weighted so that it is symmetric about the centre, and re-centred on the
// crossing until it is symmetric about the edge too, so the tails it cuts off balance.
struct Crossing {
  double position = 0;  // along the column, px
  double step = 0;      // across the edge within the window (the weighted differences' sum), DN
};

bool CrossColumn(const double* values, int first, int count, double centre, double reach, Crossing* out) {
  double diff[64];
  for (int i = 0; i + 1 < count; ++i) diff[i] = values[i + 1] - values[i];
  const double q0 = first + 0.5;  // where the difference between pixels 0 and 1 sits
  double c = centre;
  for (int iteration = 0; iteration < 4; ++iteration) {
    double sum = 0, moment = 0;
    for (int i = 0; i + 1 < count; ++i) {
      const double q = q0 + i;
      const double wd = std::clamp(reach + 0.5 - std::abs(q - c), 0.0, 1.0) * diff[i];
      sum += wd;
      moment += wd * q;
    }
    if (std::abs(sum) < 1e-9) return false;
    const double next = moment / sum;
    if (!(std::abs(next - centre) < reach)) return false;  // no edge near the line
    out->step = sum;
    const bool settled = std::abs(next - c) < 1e-3;
    c = next;
    if (settled) break;
  }
  out->position = c;
  return true;
}

// The crossings of one side's edge, and the step across the edge at each.
struct Crossings {
  std::vector<Vec2> points;
  std::vector<double> steps;  // outside minus inside, DN
};

// The edge's crossings of the pixel columns (for a side closer to horizontal) or rows between the
// ends, each searched within `half_width` px of the side's line (measured across it), in image
// pixels. False when the side leaves the image.
bool FindCrossings(const cv::Mat& gray, const Side& side, double half_width, double end, Crossings* out) {
  const bool columns = std::abs(side.along.x()) >= std::abs(side.along.y());
  const int a_axis = columns ? 0 : 1, b_axis = 1 - a_axis;  // along the side, across it
  const Vec2& n = side.normal;
  const double nb = n(b_axis);  // |nb| >= 0.707: one px along the column is |nb| px across the edge
  const double reach = half_width / std::abs(nb);
  const Vec2 from = side.p0 + end * side.along, to = side.p1 - end * side.along;
  const int a0 = static_cast<int>(std::ceil(std::min(from(a_axis), to(a_axis))));
  const int a1 = static_cast<int>(std::floor(std::max(from(a_axis), to(a_axis))));
  const int a_size = columns ? gray.cols : gray.rows, b_size = columns ? gray.rows : gray.cols;
  if (a0 < 0 || a1 >= a_size) return false;
  const size_t stride = gray.step[0];

  out->points.clear();
  out->steps.clear();
  double values[64];
  for (int a = a0; a <= a1; ++a) {
    // The side's line at this column: n.(p - mid) = 0.
    const double centre = side.mid(b_axis) - n(a_axis) * (a - side.mid(a_axis)) / nb;
    const int first = static_cast<int>(std::floor(centre - reach)) - 1;
    const int last = static_cast<int>(std::ceil(centre + reach)) + 1;
    if (first < 0 || last >= b_size) return false;
    const int count = last - first + 1;
    if (count > 64) return false;
    const uint8_t* p = columns ? gray.data + static_cast<size_t>(first) * stride + a : gray.ptr<uint8_t>(a) + first;
    const size_t step = columns ? stride : 1;
    for (int i = 0; i < count; ++i) values[i] = p[i * step];
    Crossing crossing;
    if (!CrossColumn(values, first, count, centre, reach, &crossing)) continue;
    Vec2 point;
    point(a_axis) = a;
    point(b_axis) = crossing.position;
    out->points.push_back(point);
    // Differences run along +b; the outward normal's sign there makes the step "outside minus inside".
    out->steps.push_back(nb > 0 ? crossing.step : -crossing.step);
  }
  return true;
}

// The crossings moved into the lens's undistorted pixels, and *jacobian the map's Jacobian at their
// centroid. False where the lens has no answer.
bool UndistortCrossings(const LensUndistortion& lens, std::vector<Vec2>* points, Mat2* jacobian) {
  Vec2 centre = Vec2::Zero();
  for (const Vec2& p : *points) centre += p;
  if (!MapJacobian(lens.undistort, centre / static_cast<double>(points->size()), jacobian)) return false;
  for (Vec2& p : *points) {
    Vec2 undistorted;
    if (!lens.undistort(p, &undistorted)) return false;
    p = undistorted;
  }
  return true;
}

// A total least squares line through the crossings used.
struct LineFit {
  Vec2 mean, normal;  // the crossings' centroid, the line's unit normal (outwards)
  double sigma = 0;   // RMS distance of the crossings from the line
  double scale = 1;   // undistorted distance across the line per image pixel
  int used = 0;
};

// The line through the crossings of the polarity most agree on (those of the other sign are some
// other edge), fitted twice: the second time without crossings further than 3 sigma (at least
// 0.1 px) from the first line. *use marks the crossings kept. False with fewer than kMinCrossings left.
bool FitLine(const Crossings& crossings, const Vec2& side_normal, bool undistorted, const Mat2& to_undistorted,
             std::vector<char>* use, LineFit* fit) {
  const std::vector<Vec2>& points = crossings.points;
  const std::vector<double>& steps = crossings.steps;
  const int lighter_outside =
      static_cast<int>(std::count_if(steps.begin(), steps.end(), [](double s) { return s > 0; }));
  const bool light_outside = 2 * lighter_outside >= static_cast<int>(steps.size());
  use->resize(points.size());
  for (size_t j = 0; j < points.size(); ++j) (*use)[j] = (steps[j] > 0) == light_outside;
  Vec2& mean = fit->mean;
  Vec2& normal = fit->normal;
  int& used = fit->used;
  for (int round = 0; round < 2; ++round) {
    mean.setZero();
    used = 0;
    for (size_t j = 0; j < points.size(); ++j) {
      if ((*use)[j]) mean += points[j], ++used;
    }
    if (used < kMinCrossings) return false;
    mean /= used;
    Mat2 scatter = Mat2::Zero();
    for (size_t j = 0; j < points.size(); ++j) {
      if ((*use)[j]) scatter += (points[j] - mean) * (points[j] - mean).transpose();
    }
    // The normal is the eigenvector of the smaller eigenvalue of the 2x2 scatter.
    const double sxx = scatter(0, 0), syy = scatter(1, 1), sxy = scatter(0, 1);
    const double angle = 0.5 * std::atan2(2 * sxy, sxx - syy);  // of the line's direction
    normal = Vec2(-std::sin(angle), std::cos(angle));
    if (normal.dot(side_normal) < 0) normal = -normal;
    if (undistorted) fit->scale = (to_undistorted.transpose() * normal).norm();
    double ss = 0;
    for (size_t j = 0; j < points.size(); ++j) {
      if ((*use)[j]) ss += std::pow(normal.dot(points[j] - mean), 2);
    }
    fit->sigma = std::sqrt(ss / std::max(1, used - 2));
    if (round == 0) {
      const double limit = std::max(3 * fit->sigma, 0.1 * fit->scale);
      for (size_t j = 0; j < points.size(); ++j)
        (*use)[j] = (*use)[j] && std::abs(normal.dot(points[j] - mean)) <= limit;
    }
  }
  return true;
}

// The fitted line with the covariance of its angle and offset, its contrast and its RMS.
EdgeLine DescribeLine(const Crossings& crossings, const std::vector<char>& use, const LineFit& fit) {
  const std::vector<Vec2>& points = crossings.points;
  const Vec2& mean = fit.mean;
  const Vec2& normal = fit.normal;
  const Vec2 tangent(-normal.y(), normal.x());
  double spread = 0, contrast = 0, lag0 = 0, lag1 = 0, previous = 0;
  bool have_previous = false;
  for (size_t j = 0; j < points.size(); ++j) {
    if (!use[j]) continue;
    spread += std::pow(tangent.dot(points[j] - mean), 2);
    contrast += crossings.steps[j];
    const double r = normal.dot(points[j] - mean);
    lag0 += r * r;
    if (have_previous) lag1 += r * previous;
    previous = r;
    have_previous = true;
  }
  // Neighbouring crossings err together (they share pixels of the same compression block and the
  // same rendering of the edge), so the line is less certain than independent crossings would
  // make it: the variances grow by (1 + rho) / (1 - rho) for residuals correlated by rho between
  // neighbours (an AR(1) model).
  const double rho = lag0 > 0 ? std::clamp(lag1 / lag0, 0.0, 0.8) : 0.0;
  // The floor: an edge that happens to cross every column at the same phase shows no scatter at
  // all, yet 8-bit levels and the rendering's sampling still leave ~0.01 px on each crossing.
  const double noise_floor = kMinCrossingSigma * fit.scale;
  const double variance = std::max(fit.sigma * fit.sigma, noise_floor * noise_floor) * (1 + rho) / (1 - rho);
  EdgeLine line;
  line.point = mean;
  line.normal = normal;
  // About the centroid the angle and the offset are uncorrelated.
  line.cov << variance / spread, 0, 0, variance / fit.used;
  line.contrast = contrast / fit.used;
  line.rms = fit.sigma / fit.scale;
  line.crossings = fit.used;
  return line;
}

// The side's edge from its crossings (FindCrossings), then a total least squares line through them:
// in the image, or with a lens in its undistorted pixels (the line, its covariance and its point are
// then in those; the rms stays in image pixels).
RefineFailure FitEdge(const cv::Mat& gray, const Side& side, double half_width, double end,
                      const LensUndistortion* lens, EdgeLine* line) {
  thread_local Crossings crossings;
  thread_local std::vector<char> use;
  if (!FindCrossings(gray, side, half_width, end, &crossings)) return RefineFailure::kOutsideImage;
  if (crossings.points.size() < static_cast<size_t>(kMinCrossings)) return RefineFailure::kNoEdge;
  // The crossings' noise and the thresholds below are image pixels; the undistorted map stretches
  // distances (at 60 degrees off an equidistant fisheye's axis 4x radially), by |J^T n| across a
  // line of normal n, with J the map's Jacobian, nearly constant along one tag's side.
  Mat2 to_undistorted = Mat2::Identity();
  if (lens && !UndistortCrossings(*lens, &crossings.points, &to_undistorted)) return RefineFailure::kNoCorner;
  LineFit fit;
  if (!FitLine(crossings, side.normal, lens != nullptr, to_undistorted, &use, &fit)) return RefineFailure::kNoEdge;
  *line = DescribeLine(crossings, use, fit);
  return RefineFailure::kNone;
}

// Where two lines cross, and the covariance of that point from theirs. False for lines too close to
// parallel (less than ~6 degrees apart): no corner.
bool Intersect(const EdgeLine& a, const EdgeLine& b, Vec2* point, Mat2* cov) {
  Mat2 normals;
  normals << a.normal.transpose(), b.normal.transpose();
  const double det = normals.determinant();
  if (std::abs(det) < 0.1) return false;
  const Mat2 inverse = normals.inverse();
  *point = inverse * Vec2(a.normal.dot(a.point), b.normal.dot(b.point));
  // n(phi).(x - point) = c: a change (dphi, dc) moves x by n^-1 (dc - n'(phi).(x - point) dphi).
  const auto jacobian = [&](const EdgeLine& l, int row) -> Mat2 {
    const Vec2 tangent(-l.normal.y(), l.normal.x());
    return inverse.col(row) * Eigen::RowVector2d(-tangent.dot(*point - l.point), 1);
  };
  const Mat2 ja = jacobian(a, 0), jb = jacobian(b, 1);
  *cov = ja * a.cov * ja.transpose() + jb * b.cov * jb.transpose();
  return true;
}

// A first guess of each side's line when the corners may be several pixels off: profiles across
// the side (bilinear, every kProfileStep px out to search_px + 1), averaged over each half of the
// side, and the strongest step in each half; the polarity (dark or light inside) is the one the
// eight half-profiles agree on most, so a neighbouring edge of the other sign is not taken.
RefineFailure CoarseLines(const cv::Mat& gray, const std::array<Side, 4>& sides, const CornerRefineOptions& options,
                          std::array<EdgeLine, 4>* lines) {
  const double reach = options.search_px + 1;
  const int samples = 2 * static_cast<int>(std::ceil(reach / kProfileStep)) + 1;
  const double first = -kProfileStep * (samples / 2);
  thread_local std::vector<double> profile;  // 8 half-profiles of `samples`
  profile.assign(8 * static_cast<size_t>(samples), 0.0);
  std::array<double, 8> along{};  // mean position of each half along its side
  for (int k = 0; k < 4; ++k) {
    const Side& s = sides[k];
    const double t0 = options.end_margin * s.length, t1 = (1 - options.end_margin) * s.length;
    const int count = std::clamp(static_cast<int>((t1 - t0) / 1.5), 4, 16) & ~1;
    // The sampled region's corners, which bound every sample.
    for (double t : {t0, t1}) {
      for (double o : {first, -first}) {
        if (!InsideForBilinear(gray, s.p0 + t * s.along + o * s.normal)) return RefineFailure::kOutsideImage;
      }
    }
    for (int j = 0; j < count; ++j) {
      const double t = t0 + (t1 - t0) * (j + 0.5) / count;
      const int half = 2 * k + (2 * j >= count ? 1 : 0);
      along[half] += t / (count / 2);
      const Vec2 start = s.p0 + t * s.along + first * s.normal;
      const Vec2 step = kProfileStep * s.normal;
      double* out = &profile[half * static_cast<size_t>(samples)];
      for (int i = 0; i < samples; ++i) out[i] += Bilinear(gray, start.x() + i * step.x(), start.y() + i * step.y());
    }
  }
  // Central differences going outwards; the strongest rise and fall of each half-profile.
  std::array<int, 8> rise{}, fall{};
  double rise_sum = 0, fall_sum = 0;
  const auto gradient = [&](int half, int i) {
    const double* p = &profile[half * static_cast<size_t>(samples)];
    return p[i + 1] - p[i - 1];
  };
  for (int h = 0; h < 8; ++h) {
    double best_rise = -1e30, best_fall = 1e30;
    for (int i = 1; i + 1 < samples; ++i) {
      const double g = gradient(h, i);
      if (g > best_rise) best_rise = g, rise[h] = i;
      if (g < best_fall) best_fall = g, fall[h] = i;
    }
    rise_sum += best_rise;
    fall_sum -= best_fall;
  }
  const bool light_outside = rise_sum >= fall_sum;
  for (int k = 0; k < 4; ++k) {
    Vec2 points[2];
    for (int half = 0; half < 2; ++half) {
      const int h = 2 * k + half;
      const int i = light_outside ? rise[h] : fall[h];
      // Sub-sample peak of the gradient by a parabola through its neighbours.
      double offset = first + i * kProfileStep;
      if (i >= 2 && i + 2 < samples) {
        const double gm = gradient(h, i - 1), g0 = gradient(h, i), gp = gradient(h, i + 1);
        const double curvature = gm - 2 * g0 + gp;
        if (std::abs(curvature) > 1e-9) offset += std::clamp(0.5 * (gm - gp) / curvature, -0.5, 0.5) * kProfileStep;
      }
      points[half] = sides[k].p0 + along[h] * sides[k].along + offset * sides[k].normal;
    }
    const Vec2 direction = points[1] - points[0];
    if (direction.norm() < 1e-6) return RefineFailure::kNoEdge;
    Vec2 normal = Vec2(direction.y(), -direction.x()).normalized();
    if (normal.dot(sides[k].normal) < 0) normal = -normal;
    EdgeLine& l = (*lines)[k];
    l.point = 0.5 * (points[0] + points[1]);
    l.normal = normal;
  }
  return RefineFailure::kNone;
}

double Cross(const Vec2& a, const Vec2& b) { return a.x() * b.y() - a.y() * b.x(); }

std::array<Side, 4> MakeSides(const std::array<Vec2, 4>& corners) {
  const Vec2 centroid = 0.25 * (corners[0] + corners[1] + corners[2] + corners[3]);
  std::array<Side, 4> sides;
  for (int k = 0; k < 4; ++k) sides[k] = MakeSide(corners[k], corners[(k + 1) % 4], centroid);
  return sides;
}

// Whether there is a quad to refine: an 8-bit gray image, finite corners, sides over 4 px.
bool Refinable(const cv::Mat& gray, const std::array<Vec2, 4>& corners) {
  if (gray.empty() || gray.type() != CV_8UC1) return false;
  for (const Vec2& c : corners) {
    if (!c.allFinite()) return false;
  }
  for (const Side& s : MakeSides(corners)) {
    if (!(s.length > 4)) return false;
  }
  return true;
}

// The corners where neighbouring lines cross, and their covariance. With `lens` the lines are in
// its undistorted pixels and the corners are mapped back into the image. False for lines too close
// to parallel or a corner the lens cannot map.
bool CornersFromLines(const std::array<EdgeLine, 4>& lines, const LensUndistortion* lens, std::array<Vec2, 4>* corners,
                      std::array<Mat2, 4>* cov) {
  for (int k = 0; k < 4; ++k) {
    if (!Intersect(lines[(k + 3) % 4], lines[k], &(*corners)[k], &(*cov)[k])) return false;
    if (lens) {
      const Vec2 u = (*corners)[k];
      Mat2 jacobian;
      if (!lens->distort(u, &(*corners)[k]) || !MapJacobian(lens->distort, u, &jacobian)) return false;
      (*cov)[k] = jacobian * (*cov)[k] * jacobian.transpose();
    }
  }
  return true;
}

// One pass: every side's line fitted again (FitEdge) along the quad of `corners`.
RefineFailure RefitLines(const cv::Mat& gray, const std::array<Vec2, 4>& corners, const CornerRefineOptions& options,
                         const LensUndistortion* lens, std::array<EdgeLine, 4>* lines) {
  const std::array<Side, 4> sides = MakeSides(corners);
  double area = 0;  // of the quad (shoelace)
  for (int k = 0; k < 4; ++k) area += 0.5 * Cross(corners[k], corners[(k + 1) % 4]);
  for (int k = 0; k < 4; ++k) {
    const Side& s = sides[k];
    // Within one cell of the edge on both sides, less the reach of a pixel's footprint into the
    // neighbouring cell, so the data cells stay out of the window. A cell's width across the
    // edge is the quad's height over this side (not its length: a slanted tag has narrow cells
    // across its long sides) by the cells across the tag. At least 1 px, the reach of a sharp
    // edge's differences; at most 1.5 px, as wider windows only add noise (docs/BENCHMARKS.md).
    const double cell = std::abs(area) / s.length / options.cells_across;
    const double half_width = std::clamp(cell - 1.0, 1.0, 1.5);
    const double end = std::max(options.end_margin * s.length, half_width + 1);
    if (s.length - 2 * end < 4) return RefineFailure::kNotRefinable;
    if (const RefineFailure failure = FitEdge(gray, s, half_width, end, lens, &(*lines)[k]);
        failure != RefineFailure::kNone)
      return failure;
  }
  return RefineFailure::kNone;
}

// The edges' mean contrast and the crossings' RMS about their lines, into *result.
void SummariseEdges(const std::array<EdgeLine, 4>& lines, CornerRefinement* result) {
  double rms_sq = 0;
  int crossings = 0;
  for (const EdgeLine& l : lines) {
    result->contrast += std::abs(l.contrast) / 4;
    rms_sq += l.rms * l.rms * l.crossings;
    crossings += l.crossings;
  }
  result->edge_rms = std::sqrt(rms_sq / crossings);
}

// All four sides must agree on the polarity, each clear enough (against the threshold and the
// strongest side) and straight.
RefineFailure CheckEdges(const std::array<EdgeLine, 4>& lines, const CornerRefineOptions& options) {
  double strongest = 0;
  for (const EdgeLine& l : lines) strongest = std::max(strongest, std::abs(l.contrast));
  for (const EdgeLine& l : lines) {
    if (std::abs(l.contrast) < options.min_contrast || l.contrast * lines[0].contrast <= 0)
      return RefineFailure::kLowContrast;
    if (std::abs(l.contrast) < options.min_contrast_ratio * strongest) return RefineFailure::kUnevenContrast;
    if (l.rms > options.max_edge_rms_px) return RefineFailure::kCurvedEdge;
  }
  return RefineFailure::kNone;
}

// No refined corner further from its initial one than the search reach and its slack.
bool WithinReach(const std::array<Vec2, 4>& refined, const std::array<Vec2, 4>& corners,
                 const CornerRefineOptions& options) {
  const double max_move = options.search_px + options.max_move_slack_px;
  for (int k = 0; k < 4; ++k) {
    if ((refined[k] - corners[k]).norm() > max_move) return false;
  }
  return true;
}

}  // namespace

void CornerRefineOptions::Check() const {
  util::CheckOption(cells_across >= 1, "CornerRefineOptions::cells_across", cells_across, "must be at least 1");
  util::CheckOption(std::isfinite(search_px) && search_px >= 0, "CornerRefineOptions::search_px", search_px,
                    "must be a finite number of pixels, at least 0");
  util::CheckOption(end_margin >= 0 && end_margin < 0.5, "CornerRefineOptions::end_margin", end_margin,
                    "must be at least 0 and below 0.5");
}

CornerRefinement RefineTagCorners(const cv::Mat& gray, const std::array<Eigen::Vector2d, 4>& corners,
                                  const CornerRefineOptions& options) {
  options.Check();
  CornerRefinement result;
  result.corners = corners;
  for (Mat2& c : result.corner_cov) c.setZero();
  const auto fail = [&](RefineFailure why) {
    result.failure = why;
    return result;
  };
  if (!Refinable(gray, corners)) return fail(RefineFailure::kNotRefinable);
  std::array<EdgeLine, 4> lines;
  if (const RefineFailure why = CoarseLines(gray, MakeSides(corners), options, &lines); why != RefineFailure::kNone)
    return fail(why);

  // The coarse lines are the image's; FitEdge's are undistorted ones when there is a lens, and
  // their corners are mapped back into the image.
  const LensUndistortion* lens = options.lens ? &options.lens : nullptr;
  std::array<Vec2, 4> refined;
  std::array<Mat2, 4> cov;
  if (!CornersFromLines(lines, nullptr, &refined, &cov)) return fail(RefineFailure::kNoCorner);
  for (int pass = 0; pass < std::max(1, options.iterations); ++pass) {
    if (const RefineFailure why = RefitLines(gray, refined, options, lens, &lines); why != RefineFailure::kNone)
      return fail(why);
    if (!CornersFromLines(lines, lens, &refined, &cov)) return fail(RefineFailure::kNoCorner);
  }

  SummariseEdges(lines, &result);
  if (const RefineFailure why = CheckEdges(lines, options); why != RefineFailure::kNone) return fail(why);
  if (!WithinReach(refined, corners, options)) return fail(RefineFailure::kMovedTooFar);
  result.corners = refined;
  result.corner_cov = cov;
  result.ok = true;
  return result;
}

}  // namespace hanimcap::capture
