#include "vision/spot_detect.h"

#include <algorithm>
#include <cstdint>
#include <cstring>
#include <opencv2/core/hal/intrin.hpp>
#include <numeric>
#include <unordered_map>

namespace goniocal::vision {
namespace {

// The brightest pixel of the block rows [y0, y1) x columns [x0, x0 + n): each pixel is read once,
// 16 bytes at a time.
template <typename T>
T block_max(const cv::Mat& raw, int y0, int y1, int x0, int n) {
  T best = 0;
  int x = 0;
#if CV_SIMD128
  constexpr int lanes = 16 / int(sizeof(T));
  if (n >= lanes) {
    auto m = cv::v_load(raw.ptr<T>(y0) + x0);
    for (int y = y0; y < y1; ++y) {
      const T* row = raw.ptr<T>(y) + x0;
      for (int i = 0; i + lanes <= n; i += lanes) m = cv::v_max(m, cv::v_load(row + i));
    }
    best = T(cv::v_reduce_max(m));
    x = n - n % lanes;
  }
#endif
  for (int y = y0; y < y1; ++y) {
    const T* row = raw.ptr<T>(y) + x0;
    for (int i = x; i < n; ++i) best = std::max(best, row[i]);
  }
  return best;
}

// Pixels above the plane + threshold, in ascending y * cols + x. The frame is read once in
// blocks of 8 rows x 32 columns; only a block whose brightest pixel clears the plane's lowest
// point in it (a corner: the plane is linear) is looked at pixel by pixel.
template <typename T>
std::vector<int> bright_pixels(const cv::Mat& raw, const BackgroundPlane& plane, double threshold) {
  constexpr int band = 8, group = 32;
  std::vector<int> bright;
  const double base = plane.level + threshold;
  for (int y0 = 0; y0 < raw.rows; y0 += band) {
    const int y1 = std::min(raw.rows, y0 + band);
    const double low_v = std::min(plane.slope_v * y0, plane.slope_v * (y1 - 1));
    for (int x0 = 0; x0 < raw.cols; x0 += group) {
      const int x1 = std::min(raw.cols, x0 + group);
      const double lowest = base + low_v + std::min(plane.slope_u * x0, plane.slope_u * (x1 - 1));
      if (double(block_max<T>(raw, y0, y1, x0, x1 - x0)) <= lowest - 1e-9 * (1.0 + std::abs(lowest))) continue;
      for (int y = y0; y < y1; ++y) {
        const T* row = raw.ptr<T>(y);
        const double start = base + plane.slope_v * y;
        for (int x = x0; x < x1; ++x)
          if (row[x] > start + plane.slope_u * x) bright.push_back(y * raw.cols + x);
      }
    }
  }
  std::sort(bright.begin(), bright.end());
  return bright;
}

template <typename T>
double excess(const cv::Mat& raw, const BackgroundPlane& plane, int x, int y) {
  return double(raw.at<T>(y, x)) - plane.at(x, y);
}

template <typename T>
bool isolated(const cv::Mat& raw, const BackgroundPlane& plane, int x, int y, double ratio) {
  const double own = excess<T>(raw, plane, x, y);
  bool any = false;
  for (int dy = -1; dy <= 1; ++dy)
    for (int dx = -1; dx <= 1; ++dx) {
      const int nx = x + dx, ny = y + dy;
      if ((!dx && !dy) || nx < 0 || ny < 0 || nx >= raw.cols || ny >= raw.rows) continue;
      any = true;
      if (excess<T>(raw, plane, nx, ny) >= ratio * own) return false;
    }
  return any;
}

struct UnionFind {
  std::vector<int> parent;
  explicit UnionFind(std::size_t n) : parent(n) { std::iota(parent.begin(), parent.end(), 0); }
  int find(int i) {
    while (parent[i] != i) i = parent[i] = parent[parent[i]];
    return i;
  }
  void join(int a, int b) { parent[find(a)] = find(b); }
};

template <typename T>
Detection detect(const cv::Mat& raw, const BackgroundPlane& plane, double threshold, double ratio, int full_scale) {
  Detection detection;
  std::vector<int> bright = bright_pixels<T>(raw, plane, threshold);
  const int cols = raw.cols;
  std::erase_if(bright, [&](int index) {
    const bool drop = isolated<T>(raw, plane, index % cols, index / cols, ratio);
    detection.isolated_removed += drop;
    return drop;
  });
  // 8-connectivity: join each pixel with its already-seen neighbours (left, and the row above).
  UnionFind sets(bright.size());
  for (std::size_t i = 0; i < bright.size(); ++i) {
    const int x = bright[i] % cols, y = bright[i] / cols;
    const int neighbours[4][2] = {{x - 1, y}, {x - 1, y - 1}, {x, y - 1}, {x + 1, y - 1}};
    for (const auto& n : neighbours) {
      if (n[0] < 0 || n[1] < 0 || n[0] >= cols) continue;
      const int index = n[1] * cols + n[0];
      const auto it = std::lower_bound(bright.begin(), bright.begin() + std::ptrdiff_t(i), index);
      if (it != bright.begin() + std::ptrdiff_t(i) && *it == index) sets.join(int(i), int(it - bright.begin()));
    }
  }
  std::unordered_map<int, std::size_t> component_of_root;
  for (std::size_t i = 0; i < bright.size(); ++i) {
    const int x = bright[i] % cols, y = bright[i] / cols;
    const auto [it, fresh] = component_of_root.try_emplace(sets.find(int(i)), detection.components.size());
    if (fresh) detection.components.push_back({cv::Rect(x, y, 1, 1), 0, 0.0, false});
    SpotComponent& c = detection.components[it->second];
    c.box |= cv::Rect(x, y, 1, 1);
    ++c.pixels;
    c.peak = std::max(c.peak, excess<T>(raw, plane, x, y));
    c.saturated |= raw.at<T>(y, x) >= full_scale;
  }
  return detection;
}

}  // namespace

Detection detect_components(const cv::Mat& raw, const BackgroundPlane& plane, double threshold,
                            double isolated_ratio, int full_scale) {
  if (raw.depth() == CV_8U) return detect<std::uint8_t>(raw, plane, threshold, isolated_ratio, full_scale);
  return detect<std::uint16_t>(raw, plane, threshold, isolated_ratio, full_scale);
}

}  // namespace goniocal::vision
