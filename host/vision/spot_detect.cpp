#include "vision/spot_detect.h"

#include <algorithm>
#include <cstdint>
#include <numeric>
#include <unordered_map>

namespace goniocal::vision {
namespace {

template <typename T>
std::vector<int> bright_pixels(const cv::Mat& raw, const BackgroundPlane& plane, double threshold) {
  std::vector<int> bright;  // y * cols + x, ascending
  for (int y = 0; y < raw.rows; ++y) {
    const T* row = raw.ptr<T>(y);
    double limit = plane.level + plane.slope_v * y + threshold;
    for (int x = 0; x < raw.cols; ++x, limit += plane.slope_u)
      if (row[x] > limit) bright.push_back(y * raw.cols + x);
  }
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
