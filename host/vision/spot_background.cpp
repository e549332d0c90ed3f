#include "vision/spot_background.h"

#include <Eigen/Dense>
#include <opencv2/core/hal/intrin.hpp>
#include <algorithm>
#include <array>
#include <cstdint>
#include <type_traits>
#include <cmath>
#include <vector>

namespace goniocal::vision {
namespace {

struct TileMedian {
  double u, v, value;
};

template <typename T>
double median_of(std::vector<T>& values) {
  auto mid = values.begin() + std::ptrdiff_t(values.size() / 2);
  std::nth_element(values.begin(), mid, values.end());
  return double(*mid);
}

#if CV_SIMD128
cv::v_uint8x16 splat(std::uint8_t t) { return cv::v_setall_u8(t); }
cv::v_uint16x8 splat(std::uint16_t t) { return cv::v_setall_u16(t); }
#endif

// How many of the n values are <= t (16 bytes at a time: a compare and an add per vector).
template <typename T>
std::size_t count_at_or_below(const T* values, std::size_t n, T t) {
  std::size_t count = 0, i = 0;
#if CV_SIMD128
  using Vector = decltype(splat(t));
  constexpr std::size_t lanes = Vector::nlanes;
  const Vector limit = splat(t), one = splat(T(1));
  while (i + lanes <= n) {
    Vector sum = splat(T(0));
    for (int block = 0; block < 255 && i + lanes <= n; ++block, i += lanes)  // a lane counts to 255
      sum += (cv::v_load(values + i) <= limit) & one;
    count += cv::v_reduce_sum(sum);
  }
#endif
  for (; i < n; ++i) count += values[i] <= t;
  return count;
}

// median_of, for a tile of integer pixels: the smallest value with more than half of the tile at
// or below it, found by bisection over the tile's span with counts.
template <typename T>
double tile_median(const T* values, std::size_t n) {
  T lo = values[0], hi = values[0];
  std::size_t i = 0;
#if CV_SIMD128
  constexpr std::size_t lanes = decltype(splat(lo))::nlanes;
  if (n >= lanes) {
    auto low_v = cv::v_load(values), high_v = low_v;
    for (i = lanes; i + lanes <= n; i += lanes) {
      const auto v = cv::v_load(values + i);
      low_v = cv::v_min(low_v, v);
      high_v = cv::v_max(high_v, v);
    }
    lo = T(cv::v_reduce_min(low_v));
    hi = T(cv::v_reduce_max(high_v));
  }
#endif
  for (; i < n; ++i) lo = std::min(lo, values[i]), hi = std::max(hi, values[i]);
  const std::size_t k = n / 2;
  int low = lo, high = hi;  // count(<= high) > k
  while (low < high) {
    const int mid = low + (high - low) / 2;
    if (count_at_or_below(values, n, T(mid)) > k) high = mid;
    else low = mid + 1;
  }
  return double(low);
}

double tile_median(const float* values, std::size_t n) {
  std::vector<float> copy(values, values + n);
  return median_of(copy);
}

template <typename T>
std::vector<TileMedian> tile_medians(const cv::Mat& region) {
  // Tiles of 8 px (an ROI's: up to 256 px a side) to 1/16 of the shorter side, so that a spot
  // spoils few of them; large tiles are subsampled to 8x8 pixels: the plane is fitted to up to 256
  // tile medians, so it is known far better than one median of 64.
  const int tile = std::max(8, std::min(region.cols, region.rows) / 16);
  const int step = std::max(1, tile / 8);
  std::vector<TileMedian> medians;
  medians.reserve(std::size_t((region.rows + tile - 1) / tile) * std::size_t((region.cols + tile - 1) / tile));
  // The pixels' own type: the same median as their floats.
  std::vector<T> values(std::size_t((tile + step - 1) / step) * std::size_t((tile + step - 1) / step));
  for (int y0 = 0; y0 < region.rows; y0 += tile) {
    const int y1 = std::min(region.rows, y0 + tile);
    for (int x0 = 0; x0 < region.cols; x0 += tile) {
      const int x1 = std::min(region.cols, x0 + tile);
      T* out = values.data();
      for (int y = y0; y < y1; y += step) {
        const T* row = region.ptr<T>(y);
        for (int x = x0; x < x1; x += step) *out++ = row[x];
      }
      medians.push_back({(x0 + x1 - 1) / 2.0, (y0 + y1 - 1) / 2.0, tile_median(values.data(), std::size_t(out - values.data()))});
    }
  }
  return medians;
}

// Least-squares plane through the tiles still marked as background.
Eigen::Vector3d fit_plane(const std::vector<TileMedian>& tiles, const std::vector<bool>& keep) {
  Eigen::Matrix3d normal = Eigen::Matrix3d::Zero();
  Eigen::Vector3d rhs = Eigen::Vector3d::Zero();
  for (std::size_t i = 0; i < tiles.size(); ++i) {
    if (!keep[i]) continue;
    const Eigen::Vector3d row(1.0, tiles[i].u, tiles[i].v);
    normal += row * row.transpose();
    rhs += row * tiles[i].value;
  }
  return normal.ldlt().solve(rhs);
}

// The differences of integer pixels are integers: their median and the sum of the squares under
// the clip come exactly (the same numbers as sorting them) from a histogram of |d|, with the rare
// |d| beyond it kept aside. Sampled as neighbour_difference_noise below.
template <typename T>
double integer_difference_noise(const cv::Mat& region) {
  const int row_step = std::max(1, region.rows / 64), col_step = std::max(1, (region.cols - 1) / 256);
  constexpr int bins = 1024;
  std::array<std::uint32_t, bins> count{};
  std::vector<int> beyond;
  std::size_t total = 0;
  for (int y = 0; y < region.rows; y += row_step) {
    const T* row = region.ptr<T>(y);
    for (int x = 0; x + 1 < region.cols; x += col_step, ++total) {
      const int d = std::abs(int(row[x + 1]) - int(row[x]));
      if (d < bins) ++count[std::size_t(d)];
      else beyond.push_back(d);
    }
  }
  const std::size_t k = total / 2;  // median_of's element
  std::size_t below = 0;
  int m = 0;
  while (m < bins && below + count[std::size_t(m)] <= k) below += count[std::size_t(m++)];
  double median = m;
  if (m == bins) {
    std::nth_element(beyond.begin(), beyond.begin() + std::ptrdiff_t(k - below), beyond.end());
    median = beyond[k - below];
  }
  const double robust = 1.4826 * median;
  const double clip = std::max(5.0 * robust, 2.0);
  // Integer squares summed in doubles: exact in any order (at most ~10^5 terms of <= 2^32).
  double sum = 0.0;
  std::size_t n = 0;
  for (int d = 0; d < bins && d <= clip; ++d) {
    sum += double(count[std::size_t(d)]) * (double(d) * d);
    n += count[std::size_t(d)];
  }
  for (int d : beyond)
    if (d <= clip) {
      sum += double(d) * d;
      ++n;
    }
  return n ? std::sqrt(sum / double(n) / 2.0) : 0.0;
}

// Noise of one pixel from horizontal neighbour differences: sigma = rms(d)/sqrt(2), with the
// differences clipped at 5 robust sigmas so that the spot's edges and hot pixels do not count.
template <typename T>
double neighbour_difference_noise(const cv::Mat& region) {
  if (region.cols < 2) return 0.0;
  if constexpr (std::is_integral_v<T>) return integer_difference_noise<T>(region);
  // ~64 rows and ~256 differences per row (every difference of an ROI): ~16,000 at 2048 px,
  // which fix the noise to 0.6 %.
  const int row_step = std::max(1, region.rows / 64), col_step = std::max(1, (region.cols - 1) / 256);
  std::vector<float> diffs;
  diffs.reserve(std::size_t((region.rows + row_step - 1) / row_step) * std::size_t((region.cols - 1 + col_step - 1) / col_step));
  for (int y = 0; y < region.rows; y += row_step) {
    const T* row = region.ptr<T>(y);
    for (int x = 0; x + 1 < region.cols; x += col_step) diffs.push_back(float(row[x + 1]) - float(row[x]));
  }
  std::vector<float> magnitudes(diffs.size());
  std::transform(diffs.begin(), diffs.end(), magnitudes.begin(), [](float d) { return std::abs(d); });
  const double robust = 1.4826 * median_of(magnitudes);
  const double clip = std::max(5.0 * robust, 2.0);
  double sum = 0.0;
  std::size_t n = 0;
  for (float d : diffs)
    if (std::abs(d) <= clip) {
      sum += double(d) * d;
      ++n;
    }
  return n ? std::sqrt(sum / double(n) / 2.0) : 0.0;
}

template <typename T>
BackgroundPlane fit_background(const cv::Mat& region) {
  BackgroundPlane plane;
  plane.noise = std::max(neighbour_difference_noise<T>(region), 1.0 / std::sqrt(12.0));
  const std::vector<TileMedian> tiles = tile_medians<T>(region);
  std::vector<float> values;
  for (const auto& t : tiles) values.push_back(float(t.value));
  plane.level = median_of(values);
  if (tiles.size() < 4) return plane;

  // Iteratively reject tiles far from the plane (the spot's tiles, bright clutter), refit.
  std::vector<bool> keep(tiles.size(), true);
  for (int iteration = 0; iteration < 6; ++iteration) {
    const Eigen::Vector3d p = fit_plane(tiles, keep);
    std::vector<float> residuals;
    for (std::size_t i = 0; i < tiles.size(); ++i)
      if (keep[i]) residuals.push_back(float(std::abs(tiles[i].value - (p[0] + p[1] * tiles[i].u + p[2] * tiles[i].v))));
    const double scale = std::max(1.4826 * median_of(residuals), 0.5 * plane.noise / 4.0);
    std::size_t kept = 0;
    std::vector<bool> next(tiles.size());
    for (std::size_t i = 0; i < tiles.size(); ++i) {
      const double r = tiles[i].value - (p[0] + p[1] * tiles[i].u + p[2] * tiles[i].v);
      next[i] = std::abs(r) <= 3.0 * scale + 0.5;
      kept += next[i];
    }
    plane.level = p[0];
    plane.slope_u = p[1];
    plane.slope_v = p[2];
    if (kept < 4 || next == keep) break;
    keep = std::move(next);
  }
  return plane;
}

}  // namespace

BackgroundPlane estimate_background(const cv::Mat& region) {
  CV_Assert(!region.empty() && region.channels() == 1);
  switch (region.depth()) {
    case CV_8U: return fit_background<std::uint8_t>(region);
    case CV_16U: return fit_background<std::uint16_t>(region);
    case CV_32F: return fit_background<float>(region);
  }
  CV_Error(cv::Error::StsBadArg, "estimate_background: 8U, 16U or 32F images only");
}

void subtract_background(cv::Mat& region, const BackgroundPlane& plane) {
  for (int y = 0; y < region.rows; ++y) {
    float* row = region.ptr<float>(y);
    const double start = plane.level + plane.slope_v * y;
    for (int x = 0; x < region.cols; ++x) row[x] -= float(start + plane.slope_u * x);
  }
}

}  // namespace goniocal::vision
