#include "capture/tag_search.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <mutex>
#include <stdexcept>
#include <utility>

#include <Eigen/Cholesky>
#include <Eigen/Dense>
#include <opencv2/imgproc.hpp>

extern "C" {
#include <apriltag/apriltag.h>
}

#include "capture/apriltag_family.h"
#include "capture/tag_code.h"
#include "util/option_check.h"

namespace hanimcap::capture {
namespace {

using Vec2 = Eigen::Vector2d;
using Quad = std::array<Vec2, 4>;
using MatX = Eigen::MatrixXd;

// A family's printed pattern on a grid of cells one wider on each side than apriltag's tag image
// (`total_width`): that outer ring is the paper's white margin, assumed to reach beyond. Cell
// (column, row) of the grid, rows down as printed; the black square spans cells `start` to
// `start + width_at_border` of the tag image, so the grid's column c is image column c - 1.
struct Layout {
  const apriltag_family_t* tf = nullptr;
  int image_cells = 0;       // apriltag's total_width
  int square_cells = 0;      // width_at_border
  int square_start = 0;      // first image cell of the black square
  int grid = 0;              // image_cells + 2
  MatX fixed;                // grid x grid, 1 white, 0 black, data cells 0
  std::vector<int> bit_col;  // grid cell of data bit i, most significant first as in the codes
  std::vector<int> bit_row;
  std::array<std::vector<int>, 4> turned;        // turned[r][i]: the bit at bit i's cell turned r quarters; -1: none
  std::array<std::vector<int>, 4> turned_white;  // where turned[r][i] is -1: the fixed cell's value there

  // Bit i of code `id`'s pattern turned `r` quarter turns: 1 white.
  int Bit(uint64_t code, int r, int i) const {
    const int j = turned[r][i];
    return j < 0 ? turned_white[r][i] : static_cast<int>((code >> (tf->nbits - 1 - j)) & 1u);
  }
};

Layout MakeLayout(const apriltag_family_t& tf) {
  Layout l;
  l.tf = &tf;
  l.image_cells = tf.total_width;
  l.square_cells = tf.width_at_border;
  l.square_start = (tf.total_width - tf.width_at_border) / 2;
  l.grid = l.image_cells + 2;
  // apriltag's own picture of a code with no bits set gives every cell that is not data.
  apriltag_family_t copy = tf;
  std::vector<uint64_t> zero(1, 0);
  copy.codes = zero.data();
  copy.ncodes = 1;
  image_u8_t* im = apriltag_to_image(&copy, 0);
  l.fixed = MatX::Ones(l.grid, l.grid);
  for (int r = 0; r < l.image_cells; ++r)
    for (int c = 0; c < l.image_cells; ++c) l.fixed(r + 1, c + 1) = im->buf[r * im->stride + c] > 127 ? 1.0 : 0.0;
  image_u8_destroy(im);
  std::map<std::pair<int, int>, int> bit_at;
  for (uint32_t i = 0; i < tf.nbits; ++i) {
    const int col = static_cast<int32_t>(tf.bit_x[i]) + l.square_start + 1;
    const int row = static_cast<int32_t>(tf.bit_y[i]) + l.square_start + 1;
    l.bit_col.push_back(col);
    l.bit_row.push_back(row);
    bit_at[{col, row}] = static_cast<int>(i);
  }
  for (int r = 0; r < 4; ++r) {
    for (uint32_t i = 0; i < tf.nbits; ++i) {
      int col = l.bit_col[i], row = l.bit_row[i];
      for (int k = 0; k < r; ++k) std::tie(col, row) = std::make_pair(l.grid - 1 - row, col);  // a quarter turn
      const auto it = bit_at.find({col, row});
      l.turned[r].push_back(it == bit_at.end() ? -1 : it->second);
      l.turned_white[r].push_back(it == bit_at.end() ? static_cast<int>(l.fixed(row, col)) : 0);
    }
  }
  return l;
}

const Layout& FindLayout(const std::string& family) {
  static std::mutex mutex;
  static std::map<std::string, Layout> layouts;
  const std::lock_guard<std::mutex> lock(mutex);
  auto it = layouts.find(family);
  if (it == layouts.end()) it = layouts.emplace(family, MakeLayout(SharedApriltagFamily(family))).first;
  return it->second;
}

double Phi(double x) { return 0.5 * std::erfc(-x / std::sqrt(2.0)); }

// The fraction of each grid column's light that reaches each sample position x (cells), through a
// Gaussian blur of `sigma` cells: row j, column c. The outer columns reach to infinity.
MatX BlurBasis(const std::vector<double>& x, int grid, double sigma) {
  MatX b(static_cast<long>(x.size()), grid);
  for (size_t j = 0; j < x.size(); ++j) {
    // Column c of the grid covers image cells [c - 1, c].
    for (int c = 0; c < grid; ++c) {
      const double lo = c == 0 ? 1.0 : Phi((x[j] - (c - 1)) / sigma);
      const double hi = c == grid - 1 ? 0.0 : Phi((x[j] - c) / sigma);
      b(static_cast<long>(j), c) = lo - hi;
    }
  }
  return b;
}

// The image read around the prediction: a float copy of the window (blurred for the coarse pass),
// its gradients, and where it sits.
struct Window {
  cv::Mat image, gx, gy;  // CV_32F
  int x0 = 0, y0 = 0;

  // Bilinear value and gradient at image point p; false outside the window.
  bool Sample(const Vec2& p, double* v, Vec2* g) const {
    const double x = p.x() - x0, y = p.y() - y0;
    if (!(x >= 0 && y >= 0 && x < image.cols - 1 && y < image.rows - 1)) return false;
    const int xi = static_cast<int>(x), yi = static_cast<int>(y);
    const double fx = x - xi, fy = y - yi;
    const auto at = [&](const cv::Mat& m) {
      const float* r0 = m.ptr<float>(yi) + xi;
      const float* r1 = m.ptr<float>(yi + 1) + xi;
      return (1 - fy) * ((1 - fx) * r0[0] + fx * r0[1]) + fy * ((1 - fx) * r1[0] + fx * r1[1]);
    };
    *v = at(image);
    if (g) *g = Vec2(at(gx), at(gy));
    return true;
  }
};

Window MakeWindow(const cv::Mat& gray, const cv::Rect& box, double blur_px) {
  Window w;
  w.x0 = box.x;
  w.y0 = box.y;
  gray(box).convertTo(w.image, CV_32F);
  if (blur_px > 0) cv::GaussianBlur(w.image, w.image, cv::Size(), blur_px, blur_px, cv::BORDER_REPLICATE);
  cv::Sobel(w.image, w.gx, CV_32F, 1, 0, 1, 0.5, 0, cv::BORDER_REPLICATE);
  cv::Sobel(w.image, w.gy, CV_32F, 0, 1, 1, 0.5, 0, cv::BORDER_REPLICATE);
  return w;
}

double SidePx(const Quad& q) {
  // The square root of the quad's area (shoelace): its size whatever the tilt.
  double area = 0;
  for (int k = 0; k < 4; ++k) area += q[k].x() * q[(k + 1) % 4].y() - q[(k + 1) % 4].x() * q[k].y();
  return std::sqrt(std::abs(0.5 * area));
}

double RmsDistance(const Quad& a, const Quad& b) {
  double s = 0;
  for (int k = 0; k < 4; ++k) s += (a[k] - b[k]).squaredNorm();
  return std::sqrt(s / 4);
}

bool Convex(const Quad& q) {
  int sign = 0;
  for (int k = 0; k < 4; ++k) {
    const Vec2 e0 = q[(k + 1) % 4] - q[k], e1 = q[(k + 2) % 4] - q[(k + 1) % 4];
    const double cross = e0.x() * e1.y() - e0.y() * e1.x();
    const int s = cross > 0 ? 1 : cross < 0 ? -1 : 0;
    if (s == 0 || (sign != 0 && s != sign)) return false;
    sign = s;
  }
  return true;
}

// The samples of one alignment: a grid of n x n points over the tag image in tag coordinates (unit
// square of the black square), and the pattern expected there at one blur.
struct Samples {
  int n = 0;
  std::vector<Vec2> uv;      // row-major, rows down the printed tag
  MatX bx, by;               // BlurBasis of the columns and rows
  Eigen::VectorXd expected;  // the own code's pattern at every sample, 0 black .. 1 white
};

Samples MakeSamples(const Layout& l, int n, double sigma_cells, uint64_t code) {
  Samples s;
  s.n = n;
  std::vector<double> x(n);
  for (int j = 0; j < n; ++j) x[j] = (j + 0.5) * l.image_cells / n;
  s.bx = BlurBasis(x, l.grid, sigma_cells);
  s.by = s.bx;  // the same positions down the rows
  MatX cells = l.fixed;
  for (size_t i = 0; i < l.bit_col.size(); ++i) cells(l.bit_row[i], l.bit_col[i]) = l.Bit(code, 0, int(i));
  const MatX t = s.by * cells * s.bx.transpose();
  s.expected.resize(n * n);
  s.uv.resize(n * n);
  const double w = l.square_cells;
  for (int r = 0; r < n; ++r) {
    for (int c = 0; c < n; ++c) {
      s.uv[r * n + c] = Vec2((x[c] - l.square_start) / w, 1 - (x[r] - l.square_start) / w);
      s.expected(r * n + c) = t(r, c);
    }
  }
  return s;
}

// Gauss-Newton (Levenberg-Marquardt damped) on the four corners and the black level and contrast:
// the window's pixels at the samples against black + contrast * expected.
struct Alignment {
  Quad corners;
  double black = 0, contrast = 0;
  double ssr = 0;
  int iterations = 0;
  bool ok = false;
  Eigen::Matrix<double, 10, 10> normal;  // J^T J at the end
  Eigen::VectorXd observed;              // the window at the samples, at the end
};

// Residuals and Jacobian at `corners`; false when a sample leaves the window.
bool Linearise(const Window& win, const Samples& s, const Quad& corners, double black, double contrast,
               Eigen::VectorXd* r, MatX* jac, Eigen::VectorXd* observed) {
  const int k_count = static_cast<int>(s.uv.size());
  const SquareToQuad map(corners);
  constexpr double kStep = 1e-3;
  std::array<SquareToQuad, 8> moved = {map, map, map, map, map, map, map, map};
  for (int m = 0; m < 8; ++m) {
    Quad q = corners;
    q[m / 2](m % 2) += kStep;
    moved[m] = SquareToQuad(q);
  }
  r->resize(k_count);
  if (jac) jac->resize(k_count, 10);
  observed->resize(k_count);
  for (int k = 0; k < k_count; ++k) {
    const Vec2 p = map(s.uv[k]);
    double v;
    Vec2 g;
    if (!p.allFinite() || !win.Sample(p, &v, &g)) return false;
    (*observed)(k) = v;
    (*r)(k) = v - black - contrast * s.expected(k);
    if (!jac) continue;
    for (int m = 0; m < 8; ++m) (*jac)(k, m) = g.dot((moved[m](s.uv[k]) - p) / kStep);
    (*jac)(k, 8) = -1;
    (*jac)(k, 9) = -s.expected(k);
  }
  return true;
}

Alignment Align(const Window& win, const Samples& s, const Quad& start, int max_iterations) {
  Alignment a;
  a.corners = start;
  Eigen::VectorXd r, observed;
  MatX jac;
  // The levels first, linearly at the start: Gauss-Newton needs them near to move the corners well.
  if (!Linearise(win, s, a.corners, 0, 0, &r, nullptr, &observed)) return a;
  {
    Eigen::Matrix2d ata;
    ata << s.expected.size(), s.expected.sum(), s.expected.sum(), s.expected.squaredNorm();
    const Eigen::Vector2d atb(observed.sum(), s.expected.dot(observed));
    const Eigen::Vector2d x = ata.ldlt().solve(atb);
    a.black = x(0);
    a.contrast = x(1);
  }
  if (!Linearise(win, s, a.corners, a.black, a.contrast, &r, &jac, &observed)) return a;
  a.ssr = r.squaredNorm();
  double lambda = 1e-3;
  for (a.iterations = 0; a.iterations < max_iterations; ++a.iterations) {
    const Eigen::Matrix<double, 10, 10> h = jac.transpose() * jac;
    const Eigen::Matrix<double, 10, 1> grad = jac.transpose() * r;
    bool stepped = false;
    double largest_move = 0;
    for (int attempt = 0; attempt < 8 && !stepped; ++attempt) {
      Eigen::Matrix<double, 10, 10> damped = h;
      damped.diagonal() *= 1 + lambda;
      const Eigen::Matrix<double, 10, 1> delta = -damped.ldlt().solve(grad);
      if (!delta.allFinite()) return a;
      Quad q = a.corners;
      for (int m = 0; m < 8; ++m) q[m / 2](m % 2) += delta(m);
      Eigen::VectorXd r2, obs2;
      MatX j2;
      if (Linearise(win, s, q, a.black + delta(8), a.contrast + delta(9), &r2, &j2, &obs2) &&
          r2.squaredNorm() < a.ssr) {
        a.corners = q;
        a.black += delta(8);
        a.contrast += delta(9);
        a.ssr = r2.squaredNorm();
        r = std::move(r2);
        jac = std::move(j2);
        observed = std::move(obs2);
        largest_move = delta.head<8>().cwiseAbs().maxCoeff();
        lambda = std::max(lambda * 0.3, 1e-7);
        stepped = true;
      } else {
        lambda *= 10;
      }
    }
    if (!stepped || largest_move < 1e-3) break;
  }
  a.normal = jac.transpose() * jac;
  a.observed = std::move(observed);
  a.ok = true;
  return a;
}

// How much worse every other pattern explains the aligned samples than the own code: the observed
// samples as the patterns' linear function of their data cells (the fixed cells and the levels as
// fitted), so that each code costs a quadratic form over its white cells instead of a new template.
// Returns the smallest extra squared residual (DN^2) and which code gave it (-1: a blank square).
std::pair<double, int> NearestOtherCode(const Layout& l, const Samples& s, const Alignment& a, int id,
                                        const std::vector<int>& others) {
  const int n = s.n;
  MatX z(n, n);  // observed minus the fixed cells, in units of the contrast
  const MatX fixed = s.by * l.fixed * s.bx.transpose();
  for (int r = 0; r < n; ++r)
    for (int c = 0; c < n; ++c) z(r, c) = (a.observed(r * n + c) - a.black) / a.contrast - fixed(r, c);
  const MatX h = s.by.transpose() * z * s.bx;  // grid x grid: each cell's correlation with z
  const MatX px = s.bx.transpose() * s.bx, py = s.by.transpose() * s.by;
  const int bits = static_cast<int>(l.bit_col.size());
  std::vector<int> white;
  white.reserve(bits);
  // Squared residual of the cells in `white`, less the part every code shares (z'z).
  const auto cost = [&]() {
    double lin = 0, quad = 0;
    for (int i : white) {
      lin += h(l.bit_row[i], l.bit_col[i]);
      for (int k : white) quad += px(l.bit_col[i], l.bit_col[k]) * py(l.bit_row[i], l.bit_row[k]);
    }
    return quad - 2 * lin;
  };
  const auto code_cost = [&](uint64_t code, int turn) {
    white.clear();
    for (int i = 0; i < bits; ++i)
      if (l.Bit(code, turn, i)) white.push_back(i);
    return cost();
  };
  const double own = code_cost(l.tf->codes[id], 0);
  double best = std::numeric_limits<double>::infinity();
  int nearest = -1;
  white.clear();
  best = cost();  // all data cells black
  for (int i = 0; i < bits; ++i) white.push_back(i);
  if (const double c = cost(); c < best) best = c;  // all white
  for (int other : others) {
    for (int turn = 0; turn < 4; ++turn) {
      if (other == id && turn == 0) continue;
      const double c = code_cost(l.tf->codes[other], turn);
      if (c < best) {
        best = c;
        nearest = other;
      }
    }
  }
  for (int turn = 1; turn < 4; ++turn) {
    const double c = code_cost(l.tf->codes[id], turn);
    if (c < best) {
      best = c;
      nearest = id;
    }
  }
  return {a.contrast * a.contrast * (best - own), nearest};
}

// The quad of apriltag's nearest the prediction, in the prediction's corner order, when one lies
// within `gate_px` (RMS); apriltag's winding is either way, and its first corner arbitrary.
bool MatchQuad(const std::vector<Quad>& quads, const Quad& predicted, double gate_px, Quad* best) {
  double best_rms = gate_px;
  bool found = false;
  for (const Quad& q : quads) {
    for (int reverse = 0; reverse < 2; ++reverse) {
      for (int shift = 0; shift < 4; ++shift) {
        Quad o;
        for (int k = 0; k < 4; ++k) o[k] = q[reverse ? (4 + shift - k) % 4 : (shift + k) % 4];
        const double rms = RmsDistance(o, predicted);
        if (rms <= best_rms) {
          best_rms = rms;
          *best = o;
          found = true;
        }
      }
    }
  }
  return found;
}

}  // namespace

void TagSearchOptions::Check() const {
  util::CheckOption(IsDetectableFamily(family), "TagSearchOptions::family", family,
                    "must be one of " + DetectableFamilyNames());
  util::CheckOption(util::IsFiniteNotNegative(window_sigmas), "TagSearchOptions::window_sigmas", window_sigmas,
                    "must be finite and not negative");
  util::CheckOption(util::IsFiniteNotNegative(max_growth_px), "TagSearchOptions::max_growth_px", max_growth_px,
                    "must be finite and not negative");
  util::CheckOption(util::IsFiniteNotNegative(blur_sigma_px), "TagSearchOptions::blur_sigma_px", blur_sigma_px,
                    "must be finite and not negative");
  util::CheckOption(util::IsPositiveFinite(quad_match_sigmas), "TagSearchOptions::quad_match_sigmas", quad_match_sigmas,
                    "must be positive and finite");
  util::CheckOption(util::IsPositiveFinite(max_corner_sigmas), "TagSearchOptions::max_corner_sigmas", max_corner_sigmas,
                    "must be positive and finite");
  util::CheckOption(max_iterations >= 1, "TagSearchOptions::max_iterations", max_iterations, "must be at least 1");
  util::CheckOption(util::IsFiniteNotNegative(model_error), "TagSearchOptions::model_error", model_error,
                    "must be finite and not negative");
  util::CheckOption(util::IsPositiveFinite(max_residual_ratio), "TagSearchOptions::max_residual_ratio",
                    max_residual_ratio, "must be positive and finite");
  util::CheckOption(util::IsPositiveFinite(min_contrast), "TagSearchOptions::min_contrast", min_contrast,
                    "must be positive and finite");
  util::CheckOption(util::IsPositiveFinite(min_side_px), "TagSearchOptions::min_side_px", min_side_px,
                    "must be positive and finite");
  util::CheckOption(util::IsPositiveFinite(min_code_gap), "TagSearchOptions::min_code_gap", min_code_gap,
                    "must be positive and finite");
}

const char* SearchFailureName(SearchFailure failure) {
  switch (failure) {
    case SearchFailure::kNone:
      return "none";
    case SearchFailure::kOutsideImage:
      return "outside";
    case SearchFailure::kNoFit:
      return "no-fit";
    case SearchFailure::kLowContrast:
      return "low-contrast";
    case SearchFailure::kMovedTooFar:
      return "moved-too-far";
    case SearchFailure::kResidual:
      return "residual";
    case SearchFailure::kCode:
      return "code";
  }
  return "?";
}

double EstimateImageNoise(const cv::Mat& gray) {
  if (gray.type() != CV_8UC1 || gray.rows < 3 || gray.cols < 3)
    throw std::invalid_argument("EstimateImageNoise: needs an 8-bit gray image of at least 3 x 3 pixels");
  std::vector<int> histogram(4 * 255 * 4 + 1, 0);
  long count = 0;
  for (int y = 1; y + 1 < gray.rows; y += 4) {
    const uint8_t* a = gray.ptr<uint8_t>(y - 1);
    const uint8_t* b = gray.ptr<uint8_t>(y);
    const uint8_t* c = gray.ptr<uint8_t>(y + 1);
    for (int x = 1; x + 1 < gray.cols; ++x) {
      const int l =
          a[x - 1] - 2 * a[x] + a[x + 1] - 2 * (b[x - 1] - 2 * b[x] + b[x + 1]) + c[x - 1] - 2 * c[x] + c[x + 1];
      ++histogram[std::abs(l)];
      ++count;
    }
  }
  long seen = 0;
  int median = 0;
  while (median < static_cast<int>(histogram.size()) && 2 * (seen + histogram[median]) < count)
    seen += histogram[median++];
  // For Gaussian noise of sigma s the mask's response has sigma 6 s (its weights' norm), and the
  // median of its absolute value is 0.6745 of that. A floor for the rounding to whole DN.
  return std::max(0.5, median / (6 * 0.6745));
}

namespace {

// The scales a search works at: the tag's cell, and the blur the pattern is seen through: the
// pixel's area (a variance of 1/12 px^2), the bilinear interpolation of the samples (1/6 on average)
// and the lens's; and a coarse pass's, wide enough to see the square from a prediction a few pixels
// off.
struct Scales {
  double cell_px = 0;
  double fine_px = 0;
  double coarse_px = 0;
};

Scales ScalesOf(const Layout& layout, const TagSearchOptions& options, const PredictedTag& predicted) {
  Scales s;
  s.cell_px = SidePx(predicted.corners) / layout.square_cells;
  s.fine_px = std::sqrt(0.25 + options.blur_sigma_px * options.blur_sigma_px);
  s.coarse_px = std::max(s.fine_px, 1.2 * s.cell_px);
  return s;
}

}  // namespace

cv::Rect TagSearch::SearchWindow(cv::Size image, const PredictedTag& predicted) const {
  for (const Vec2& c : predicted.corners)
    if (!c.allFinite()) return {};
  if (!(std::isfinite(predicted.sigma_px) && predicted.sigma_px > 0)) return {};
  const Layout& layout = FindLayout(options_.family);
  const Scales scales = ScalesOf(layout, options_, predicted);
  Eigen::Vector2d lo = predicted.corners[0], hi = predicted.corners[0];
  for (const Vec2& c : predicted.corners) {
    lo = lo.cwiseMin(c);
    hi = hi.cwiseMax(c);
  }
  const double grow = std::min(options_.max_growth_px, options_.window_sigmas * predicted.sigma_px) +
                      scales.cell_px * (layout.image_cells - layout.square_cells) / 2.0 + 3 * scales.coarse_px + 2;
  return cv::Rect(cv::Point(static_cast<int>(std::floor(lo.x() - grow)), static_cast<int>(std::floor(lo.y() - grow))),
                  cv::Point(static_cast<int>(std::ceil(hi.x() + grow)) + 1,
                            static_cast<int>(std::ceil(hi.y() + grow)) + 1)) &
         cv::Rect(0, 0, image.width, image.height);
}

TagSearch::TagSearch(const TagSearchOptions& options)
    : options_(options), quads_([&] {
        options.Check();
        TagDetectorOptions d;
        d.family = options.family;
        return d;
      }()) {}

TagSearchResult TagSearch::Find(const cv::Mat& gray, double noise_dn, const PredictedTag& predicted,
                                const std::vector<int>& others) {
  const Layout& layout = FindLayout(options_.family);
  for (int id : others) {
    if (id < 0 || static_cast<uint32_t>(id) >= layout.tf->ncodes)
      throw std::invalid_argument("TagSearch: " + options_.family + " has no code " + std::to_string(id));
  }
  if (predicted.id < 0 || static_cast<uint32_t>(predicted.id) >= layout.tf->ncodes)
    throw std::invalid_argument("TagSearch: " + options_.family + " has no code " + std::to_string(predicted.id));
  if (gray.type() != CV_8UC1) throw std::invalid_argument("TagSearch: the image must be 8-bit gray (CV_8UC1)");
  TagSearchResult out;
  out.failure = SearchFailure::kOutsideImage;
  for (const Vec2& c : predicted.corners)
    if (!c.allFinite()) return out;
  if (!(std::isfinite(predicted.sigma_px) && predicted.sigma_px > 0 && std::isfinite(noise_dn) && noise_dn > 0))
    throw std::invalid_argument("TagSearch: the prediction's sigma and the noise must be positive and finite");

  const Scales scales = ScalesOf(layout, options_, predicted);
  const double cell_px = scales.cell_px, fine_px = scales.fine_px, coarse_px = scales.coarse_px;
  const cv::Rect box = SearchWindow(gray.size(), predicted);
  if (box.width < 4 || box.height < 4) return out;

  // The start: one of apriltag's quads that matches the prediction, or the prediction.
  Quad start = predicted.corners;
  const double gate_px = options_.quad_match_sigmas * predicted.sigma_px * std::sqrt(2.0);
  const bool from_quad = MatchQuad(quads_.FindQuads(gray, box), predicted.corners, gate_px, &start);

  // Samples about one per pixel across the tag image, at least 12 and at most 40 per side.
  const int n = std::clamp(static_cast<int>(std::lround(cell_px * layout.image_cells)), 12, 40);
  const uint64_t code = layout.tf->codes[predicted.id];
  Alignment a;
  a.corners = start;
  if (!from_quad) {
    const Window coarse = MakeWindow(gray, box, std::sqrt(coarse_px * coarse_px - fine_px * fine_px));
    a = Align(coarse, MakeSamples(layout, n, coarse_px / cell_px, code), start, options_.max_iterations);
    out.iterations = a.iterations;
    if (!a.ok) return out;
  }
  const Window fine = MakeWindow(gray, box, 0);
  const double fine_cell_px = SidePx(a.corners) / layout.square_cells;
  const Samples samples = MakeSamples(layout, n, fine_px / fine_cell_px, code);
  a = Align(fine, samples, a.corners, options_.max_iterations);
  out.iterations += a.iterations;
  if (!a.ok) return out;

  out.residual_rms = std::sqrt(a.ssr / samples.uv.size());
  out.contrast = a.contrast;
  out.tag.corners = a.corners;
  const auto fail = [&](SearchFailure why) {
    out.failure = why;
    return out;
  };
  if (!Convex(a.corners) || ShortestSidePx(a.corners) < options_.min_side_px) return fail(SearchFailure::kNoFit);
  if (a.contrast < options_.min_contrast) return fail(SearchFailure::kLowContrast);
  if (RmsDistance(a.corners, predicted.corners) > options_.max_corner_sigmas * predicted.sigma_px * std::sqrt(2.0))
    return fail(SearchFailure::kMovedTooFar);
  out.sigma = std::hypot(noise_dn, options_.model_error * a.contrast);
  if (out.residual_rms > options_.max_residual_ratio * out.sigma) return fail(SearchFailure::kResidual);

  // Samples denser than the pixels are not independent: the gap and the covariance count pixels.
  const double pixels = std::pow(SidePx(a.corners) * layout.image_cells / layout.square_cells, 2);
  const double density = std::min(1.0, pixels / static_cast<double>(samples.uv.size()));
  const auto [gap, nearest] = NearestOtherCode(layout, samples, a, predicted.id, others);
  out.code_gap = density * gap / (out.sigma * out.sigma);
  out.nearest_other = nearest;
  if (!(out.code_gap >= options_.min_code_gap)) return fail(SearchFailure::kCode);

  const double dof = std::max(1.0, static_cast<double>(samples.uv.size()) - 10);
  const double variance = std::max(out.sigma * out.sigma, a.ssr / dof) / density;
  const Eigen::Matrix<double, 10, 10> cov = variance * a.normal.inverse();
  out.failure = SearchFailure::kNone;
  TagObservation& t = out.tag;
  t.family = options_.family;
  t.id = predicted.id;
  t.corners = a.corners;
  for (int k = 0; k < 4; ++k) t.corner_cov[k] = cov.block<2, 2>(2 * k, 2 * k);
  t.margin = out.code_gap;
  t.predicted = from_quad ? Prediction::kQuad : Prediction::kAligned;
  return out;
}

}  // namespace hanimcap::capture
