#include "vision/spot_background.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <vector>

namespace goniocal::vision {
namespace {

struct TileMedian {
  double u, v, value;
};

double median_of(std::vector<float>& values) {
  auto mid = values.begin() + values.size() / 2;
  std::nth_element(values.begin(), mid, values.end());
  return *mid;
}

template <typename T>
std::vector<TileMedian> tile_medians(const cv::Mat& region) {
  // Tiles of 8 px (an ROI's: up to 256 px a side) to 1/16 of the shorter side, so that a spot
  // spoils few of them; large tiles are subsampled to 8x8 pixels: the plane is fitted to up to 256
  // tile medians, so it is known far better than one median of 64.
  const int tile = std::max(8, std::min(region.cols, region.rows) / 16);
  const int step = std::max(1, tile / 8);
  std::vector<TileMedian> medians;
  std::vector<float> values;
  for (int y0 = 0; y0 < region.rows; y0 += tile) {
    const int y1 = std::min(region.rows, y0 + tile);
    for (int x0 = 0; x0 < region.cols; x0 += tile) {
      const int x1 = std::min(region.cols, x0 + tile);
      values.clear();
      for (int y = y0; y < y1; y += step) {
        const T* row = region.ptr<T>(y);
        for (int x = x0; x < x1; x += step) values.push_back(float(row[x]));
      }
      medians.push_back({(x0 + x1 - 1) / 2.0, (y0 + y1 - 1) / 2.0, median_of(values)});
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

// Noise of one pixel from horizontal neighbour differences: sigma = rms(d)/sqrt(2), with the
// differences clipped at 5 robust sigmas so that the spot's edges and hot pixels do not count.
template <typename T>
double neighbour_difference_noise(const cv::Mat& region) {
  if (region.cols < 2) return 0.0;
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
