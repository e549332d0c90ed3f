// Plain chessboards: the same candidates and refinement, minus bars and origin. Without bars
// there is no scale and no fence, so candidates come from a small pyramid (an X-junction looks
// the same at every scale; the pyramid only helps blurred or tiny boards), and the board is
// grown as a lattice from the strongest candidates: each step predicts the next corner from the
// last two, and snaps to a candidate within 0.3 of the local spacing.
//
// Numbering: row-major from corner (1, 1) of the board frame (OpenCV's convention). A plain
// board looks the same after a half turn (and a square one after a quarter turn) unless the
// colours tell the turns apart (a half turn swaps the colours when columns + rows is odd); the
// orientations the colours allow are counted, and when more than one is left the output says
// the order is ambiguous (ids then start at the corner nearest the image's top-left).
#include <algorithm>
#include <cmath>
#include <map>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include "chessboard/detect.h"
#include "chessboard/detect_steps.h"

namespace goniocal::chessboard {

namespace {

constexpr double kSnap = 0.3;
// The weaker candidates that complete a lattice: this fraction of the pre-selection threshold.
constexpr double kWeakFraction = 0.25;

struct Lattice {
  std::map<std::pair<int, int>, cv::Point2d> points;  // (i, j) -> pixel
  int min_i = 0, max_i = 0, min_j = 0, max_j = 0;
  cv::Point2d v1, v2;  // the seed's steps along i and j
};

// A lattice of one point, the seed, with its steps to two neighbours; false if it has none.
bool seed_lattice(const std::vector<CornerCandidate>& cands, std::size_t seed, Lattice& lat) {
  const cv::Point2d p0 = cands[seed].position;
  // Nearest neighbours of the seed.
  std::vector<std::pair<double, std::size_t>> near;
  for (std::size_t c = 0; c < cands.size(); ++c) {
    if (c != seed) near.emplace_back(cv::norm(cands[c].position - p0), c);
  }
  if (near.size() < 3) return false;
  std::partial_sort(near.begin(), near.begin() + std::min<std::size_t>(6, near.size()), near.end());
  cv::Point2d v1 = cands[near[0].second].position - p0, v2;
  bool found = false;
  for (std::size_t k = 1; k < std::min<std::size_t>(6, near.size()) && !found; ++k) {
    cv::Point2d v = cands[near[k].second].position - p0;
    double sine = std::abs(v1.x * v.y - v1.y * v.x) / (cv::norm(v1) * cv::norm(v));
    double ratio = cv::norm(v) / cv::norm(v1);
    if (sine > 0.85 && ratio < 2.0) v2 = v, found = true;  // not the diagonal (sine 0.7)
  }
  if (!found) return false;
  // i cross j keeps the image's handedness, so that the board's four turns cover every lattice
  // (a camera does not mirror).
  if (v1.x * v2.y - v1.y * v2.x < 0) std::swap(v1, v2);
  lat = {};
  lat.points[{0, 0}] = p0;
  lat.v1 = v1, lat.v2 = v2;
  return true;
}

// Grows the lattice from every point it has: each step predicts the next point from the last
// two and snaps to a candidate within kSnap of the spacing. False when it runs away (a texture).
bool extend(const std::vector<CornerCandidate>& cands, Lattice& lat) {
  std::vector<std::pair<int, int>> queue;
  for (const auto& kv : lat.points) queue.push_back(kv.first);
  auto snap = [&](cv::Point2d pred, double spacing, cv::Point2d& out) {
    double best = kSnap * spacing;
    bool any = false;
    for (const CornerCandidate& c : cands) {
      double d = cv::norm(c.position - pred);
      if (d < best) best = d, out = c.position, any = true;
    }
    return any;
  };
  for (std::size_t q = 0; q < queue.size(); ++q) {
    auto [i, j] = queue[q];
    const cv::Point2d here = lat.points[{i, j}];
    const int steps[4][2] = {{1, 0}, {-1, 0}, {0, 1}, {0, -1}};
    for (const auto& s : steps) {
      std::pair<int, int> next{i + s[0], j + s[1]};
      if (lat.points.count(next)) continue;
      // Step from the opposite neighbour if known (follows perspective), else the seed's vector.
      std::pair<int, int> back{i - s[0], j - s[1]};
      cv::Point2d step = lat.points.count(back) ? here - lat.points[back]
                                                : (s[0] != 0 ? lat.v1 * s[0] : lat.v2 * s[1]);
      cv::Point2d at;
      if (!snap(here + step, cv::norm(step), at)) continue;
      // The same candidate must not be two lattice points.
      bool duplicate = false;
      for (const auto& kv : lat.points) duplicate |= cv::norm(kv.second - at) < 1e-9;
      if (duplicate) continue;
      lat.points[next] = at;
      queue.push_back(next);
      if (lat.points.size() > 4000) return false;
    }
  }
  lat.min_i = lat.max_i = lat.points.begin()->first.first;
  lat.min_j = lat.max_j = lat.points.begin()->first.second;
  for (const auto& kv : lat.points) {
    lat.min_i = std::min(lat.min_i, kv.first.first), lat.max_i = std::max(lat.max_i, kv.first.first);
    lat.min_j = std::min(lat.min_j, kv.first.second), lat.max_j = std::max(lat.max_j, kv.first.second);
  }
  return true;
}

// A window of the lattice: ni x nj points starting at (i0, j0).
struct Window {
  int i0 = 0, j0 = 0, ni = 0, nj = 0;
};

bool has(const Lattice& lat, int i, int j) { return lat.points.count({i, j}) != 0; }

// Every fully populated window of the asked size (either way round) in the lattice.
std::vector<Window> complete_windows(const Lattice& lat, int cols, int rows) {
  std::vector<Window> out;
  for (int turn = 0; turn < (cols == rows ? 1 : 2); ++turn) {
    const int ni = turn == 0 ? cols : rows, nj = turn == 0 ? rows : cols;
    for (int i0 = lat.min_i; i0 + ni - 1 <= lat.max_i; ++i0) {
      for (int j0 = lat.min_j; j0 + nj - 1 <= lat.max_j; ++j0) {
        bool full = true;
        for (int i = i0; i < i0 + ni && full; ++i) {
          for (int j = j0; j < j0 + nj && full; ++j) full = has(lat, i, j);
        }
        if (full) out.push_back({i0, j0, ni, nj});
      }
    }
  }
  return out;
}

// Whether the checker pattern goes on beyond the window: a board larger than the window has
// squares of alternating colour one line beyond the window's outermost squares, a board of the
// window's size has its margin there (stray lattice points beyond a board's edge, where its
// outer squares meet the margin and the background, fill some of the next line but never
// continue the pattern). Squares are sampled through the homography of the window's points;
// a side whose squares lie outside the image does not count as going on.
bool pattern_goes_on(const cv::Mat& grey, const Lattice& lat, const Window& w) {
  std::vector<cv::Point2f> src, dst;
  for (int i = w.i0; i < w.i0 + w.ni; ++i) {
    for (int j = w.j0; j < w.j0 + w.nj; ++j) {
      src.emplace_back(static_cast<float>(i), static_cast<float>(j));
      dst.emplace_back(lat.points.at({i, j}));
    }
  }
  const cv::Mat hm = cv::findHomography(src, dst, 0);
  if (hm.empty()) return false;
  const cv::Matx33d h(hm);
  // Mean grey of the square centred at lattice point (x, y) (half-integers), NaN off the image.
  auto square = [&](double x, double y) {
    const cv::Point2d c = apply_homography(h, {x, y});
    const double side = std::min(cv::norm(apply_homography(h, {x + 0.5, y}) - apply_homography(h, {x - 0.5, y})),
                                 cv::norm(apply_homography(h, {x, y + 0.5}) - apply_homography(h, {x, y - 0.5})));
    return patch_mean(grey, c, std::max(1, static_cast<int>(0.15 * side)));
  };
  // The window's own squares set the colours: parity p of (floor x + floor y) is black or white.
  double sum[2] = {0, 0};
  int count[2] = {0, 0};
  for (int i = w.i0; i + 1 < w.i0 + w.ni; ++i) {
    for (int j = w.j0; j + 1 < w.j0 + w.nj; ++j) {
      const double v = square(i + 0.5, j + 0.5);
      if (!std::isnan(v)) sum[(i + j) & 1] += v, ++count[(i + j) & 1];
    }
  }
  if (count[0] == 0 || count[1] == 0) return false;
  const int dark = sum[0] / count[0] < sum[1] / count[1] ? 0 : 1;
  const double contrast = std::abs(sum[0] / count[0] - sum[1] / count[1]);
  // The squares between the first and second lines beyond each side.
  const int i1 = w.i0 + w.ni - 1, j1 = w.j0 + w.nj - 1;
  const struct {
    bool along_j;  // the side runs along j (beyond an i side)
    double beyond;
  } sides[4] = {{true, w.i0 - 1.5}, {true, i1 + 1.5}, {false, w.j0 - 1.5}, {false, j1 + 1.5}};
  for (const auto& side : sides) {
    double dark_sum = 0, light_sum = 0;
    int dark_n = 0, light_n = 0, expected = 0;
    const int from = side.along_j ? w.j0 - 1 : w.i0 - 1, to = side.along_j ? j1 + 1 : i1 + 1;
    for (int k = from; k < to; ++k) {
      const double x = side.along_j ? side.beyond : k + 0.5, y = side.along_j ? k + 0.5 : side.beyond;
      ++expected;
      const double v = square(x, y);
      if (std::isnan(v)) continue;
      const int parity = (static_cast<int>(std::floor(x)) + static_cast<int>(std::floor(y))) & 1;
      if (parity == dark) dark_sum += v, ++dark_n;
      else light_sum += v, ++light_n;
    }
    if (dark_n + light_n < expected / 2 || dark_n == 0 || light_n == 0) continue;
    if (light_sum / light_n - dark_sum / dark_n > 0.5 * contrast) return true;
  }
  return false;
}

}  // namespace

Detection detect_plain(const cv::Mat& grey, const PlainBoard& board, const DetectorOptions& options) {
  Detection det;
  const int want = board.corner_count();
  std::string last_reason = "no board: no grid of corners found";
  cv::Mat level = grey;
  double factor = 1.0;
  for (int l = 0; l < 4 && std::min(level.cols, level.rows) >= 64; ++l) {
    ResponseWindow window{2, 8};
    const CornerResponseMap response = corner_response_map(level, {0, 0, level.cols, level.rows}, window);
    std::vector<CornerCandidate> cands = select_corner_candidates(level, response, options.preselect_mu);
    // Level pixel x is the full-resolution block whose centre is factor * x + (factor - 1) / 2.
    for (auto& c : cands) c.position = c.position * factor + cv::Point2d(1, 1) * ((factor - 1) / 2);
    det.candidates = static_cast<int>(cands.size());
    // Weaker candidates, computed when a lattice needs them: the corners a strong lattice lacks
    // (under a steep view, in the shade, near the board's edge) are often only weak.
    std::vector<CornerCandidate> weak;
    bool weak_found = false;
    // Seeds: the strongest candidates; the first lattice of the right size wins.
    for (std::size_t seed = 0; seed < std::min<std::size_t>(cands.size(), 40); ++seed) {
      Lattice lat;
      if (!seed_lattice(cands, seed, lat) || !extend(cands, lat)) continue;
      if (static_cast<int>(lat.points.size()) < std::max(6, want / 2)) continue;
      // The asked-for grid inside the lattice: exactly one complete window of its size, and no
      // line beyond it that a larger board would fill.
      std::vector<Window> windows = complete_windows(lat, board.inner_cols, board.inner_rows);
      if (windows.empty()) {
        // A lattice smaller than the board or with holes: grow it on the weaker candidates too.
        if (!weak_found) {
          weak = select_corner_candidates(level, response, kWeakFraction * options.preselect_mu);  // the same map
          for (auto& c : weak) c.position = c.position * factor + cv::Point2d(1, 1) * ((factor - 1) / 2);
          weak_found = true;
        }
        if (!extend(weak, lat)) continue;
        windows = complete_windows(lat, board.inner_cols, board.inner_rows);
      }
      const int li = lat.max_i - lat.min_i + 1, lj = lat.max_j - lat.min_j + 1;
      const std::string found = "a grid of " + std::to_string(std::max(li, lj)) + "x" + std::to_string(std::min(li, lj)) +
                                " (" + std::to_string(lat.points.size()) + " corners)";
      const std::string asked = std::to_string(board.inner_cols) + "x" + std::to_string(board.inner_rows);
      if (windows.empty()) {
        last_reason = found + " was found, not the " + asked + " asked for (partly hidden, or a board of another size)";
        continue;
      }
      // Of several windows (a lattice with strays along an edge), the one the pattern ends
      // around; none when the board is larger than the one asked for.
      std::vector<Window> bounded;
      for (const Window& w : windows) {
        if (!pattern_goes_on(grey, lat, w)) bounded.push_back(w);
      }
      if (bounded.size() != 1) {
        last_reason = found + " was found, larger than the " + asked +
                      " asked for (a board of another size: give its inner corners)";
        continue;
      }
      const Window w = bounded.front();
      const int ni = w.ni, nj = w.nj, min_i = w.i0, max_i = w.i0 + w.ni - 1, min_j = w.j0, max_j = w.j0 + w.nj - 1;
      // Orientations: lattice (i, j) -> board (c, r). Rows must run along the longer side when
      // the sizes differ; a camera does not mirror, so only turns are allowed.
      struct Orientation {
        std::vector<DetectedCorner> corners;
        bool colours_ok = true;
      };
      std::vector<Orientation> fits_colour;
      auto pos = [&](int i, int j) { return lat.points.at({i, j}); };
      for (int turn = 0; turn < 4; ++turn) {
        // Lattice axis a (i) maps to board column direction when turn is even.
        bool swap = turn % 2 == 1;
        int cols = swap ? nj : ni, rows = swap ? ni : nj;
        if (cols != board.inner_cols || rows != board.inner_rows) continue;
        Orientation o;
        o.corners.resize(static_cast<std::size_t>(want));
        for (int c = 1; c <= cols; ++c) {
          for (int r = 1; r <= rows; ++r) {
            int i = 0, j = 0;
            switch (turn) {
              case 0: i = min_i + c - 1, j = min_j + r - 1; break;
              case 1: i = max_i - (r - 1), j = min_j + c - 1; break;
              case 2: i = max_i - (c - 1), j = max_j - (r - 1); break;
              default: i = min_i + r - 1, j = max_j - (c - 1); break;
            }
            int id = (r - 1) * board.inner_cols + (c - 1);
            o.corners[static_cast<std::size_t>(id)] = {id, pos(i, j), 0.0};
          }
        }
        // Handedness: board x cross board y must keep the image's sign (no mirror).
        cv::Point2d ex = o.corners[1].position - o.corners[0].position;
        cv::Point2d ey = o.corners[static_cast<std::size_t>(board.inner_cols)].position - o.corners[0].position;
        if (ex.x * ey.y - ex.y * ey.x <= 0) continue;
        // Colour: the square between corners (1,1), (2,1), (1,2), (2,2) is (1,1): black iff even.
        cv::Point2d centre = (o.corners[0].position + o.corners[static_cast<std::size_t>(board.inner_cols + 1)].position) * 0.5;
        cv::Point2d centre2 = (o.corners[1].position + o.corners[static_cast<std::size_t>(board.inner_cols + 2)].position) * 0.5;
        int half = std::max(1, static_cast<int>(0.15 * cv::norm(ex)));
        double a = patch_mean(grey, centre, half), b = patch_mean(grey, centre2, half);
        o.colours_ok = !(std::isnan(a) || std::isnan(b)) && a < b;  // square (1,1) black, (2,1) white
        if (o.colours_ok) fits_colour.push_back(std::move(o));
      }
      if (fits_colour.empty()) {
        last_reason = "the grid's colours do not match a chessboard of this size";
        continue;
      }
      // Deterministic choice among the orders the colours allow.
      auto top_left = [](const Orientation& o) { return o.corners[0].position.x + o.corners[0].position.y; };
      std::sort(fits_colour.begin(), fits_colour.end(),
                [&](const Orientation& x, const Orientation& y) { return top_left(x) < top_left(y); });
      det.corners = fits_colour.front().corners;
      det.order_ambiguous = fits_colour.size() > 1;
      if (det.order_ambiguous) {
        det.note = std::to_string(fits_colour.size()) +
                   " orders fit this board under rotation; ids start at the corner nearest the image's top-left";
      }
      // Refinement at full resolution along the local grid directions.
      for (DetectedCorner& corner : det.corners) {
        int c = corner.id % board.inner_cols, r = corner.id / board.inner_cols;
        auto at = [&](int cc, int rr) { return det.corners[static_cast<std::size_t>(rr * board.inner_cols + cc)].position; };
        cv::Point2d dx = c + 1 < board.inner_cols ? at(c + 1, r) - at(c, r) : at(c, r) - at(c - 1, r);
        cv::Point2d dy = r + 1 < board.inner_rows ? at(c, r + 1) - at(c, r) : at(c, r) - at(c, r - 1);
        double spacing = std::min(cv::norm(dx), cv::norm(dy));
        double radius = std::clamp(0.4 * spacing, 3.0, 15.0);  // as for the improved board
        RefinedCorner refined = options.refinement == Refinement::edge_model
                                    ? refine_edge_model(grey, corner.position, dx, dy, radius)
                                    : refine_forstner(grey, corner.position, std::min(radius, 0.25 * spacing));
        if (!refined.ok) {
          det.corners.clear();
          det.reason = "corner " + std::to_string(corner.id) + " could not be located to sub-pixel accuracy";
          return det;
        }
        corner.position = refined.position;
        corner.sigma = refined.sigma;
      }
      det.ok = true;
      return det;
    }
    cv::Mat smaller;
    cv::resize(level, smaller, {}, 0.5, 0.5, cv::INTER_AREA);
    level = smaller;
    factor *= 2;
  }
  det.reason = last_reason;
  return det;
}

}  // namespace goniocal::chessboard
