#include "vision/spot.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "io/error.h"
#include "vision/spot_background.h"
#include "vision/spot_detect.h"
#include "vision/spot_estimators.h"

namespace goniocal::vision {
namespace {

constexpr double nan = std::numeric_limits<double>::quiet_NaN();

int container_full_scale(const cv::Mat& image) { return image.depth() == CV_8U ? 255 : 65535; }

void check_image(const cv::Mat& image, const SpotOptions& options) {
  if (image.empty()) throw Error(ErrorKind::bad_input, "spot: the image is empty");
  if (image.channels() != 1 || (image.depth() != CV_8U && image.depth() != CV_16U))
    throw Error(ErrorKind::bad_input, "spot: the image has " + std::to_string(image.channels()) +
                                          " channel(s) of depth code " + std::to_string(image.depth()) +
                                          "; expected one 8- or 16-bit channel");
  if (options.full_scale < 0 || options.full_scale > container_full_scale(image))
    throw Error(ErrorKind::bad_input, "spot: full scale " + std::to_string(options.full_scale) +
                                          " does not fit the image's pixel type");
}

// Replaces the window's isolated bright pixels (hot pixels, one-pixel cosmic-ray hits beside
// the spot) by the median of their neighbours, so that no estimator sees them.
void clean_isolated_pixels(cv::Mat& window, double threshold, double ratio) {
  const cv::Mat original = window.clone();
  for (int y = 0; y < window.rows; ++y)
    for (int x = 0; x < window.cols; ++x) {
      const float centre = original.at<float>(y, x);
      if (centre <= threshold) continue;
      float neighbours[8];
      int n = 0;
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx) {
          const int nx = x + dx, ny = y + dy;
          if ((dx || dy) && nx >= 0 && ny >= 0 && nx < window.cols && ny < window.rows)
            neighbours[n++] = original.at<float>(ny, nx);
        }
      if (n == 0 || *std::max_element(neighbours, neighbours + n) >= ratio * centre) continue;
      std::nth_element(neighbours, neighbours + n / 2, neighbours + n);
      window.at<float>(y, x) = neighbours[n / 2];
    }
}

cv::Rect search_region(const cv::Mat& image, const SpotOptions& options) {
  const cv::Rect frame(0, 0, image.cols, image.rows);
  if (!options.predicted) return frame;
  const int r = std::max(4, options.search_radius);
  const int cx = int(std::lround(options.predicted->x)), cy = int(std::lround(options.predicted->y));
  return cv::Rect(cx - r, cy - r, 2 * r + 1, 2 * r + 1) & frame;
}

bool touches_edge(const cv::Rect& box, const cv::Rect& area) {
  return box.x <= area.x || box.y <= area.y || box.x + box.width >= area.x + area.width ||
         box.y + box.height >= area.y + area.height;
}

// `cut_by_region` reports a spot that touches the searched region's border (ROI mode).
SpotResult measure_region(const cv::Mat& image, cv::Rect region, const SpotOptions& options, bool& cut_by_region) {
  cut_by_region = false;
  const int full_scale = options.full_scale ? options.full_scale : container_full_scale(image);
  SpotResult result;
  result.u = result.v = nan;
  result.searched = region;
  if (region.area() == 0) return result;  // the prediction lies outside the frame

  const cv::Mat raw = image(region);
  const BackgroundPlane plane = estimate_background(raw);
  result.noise = plane.noise;
  result.background = plane.at((region.width - 1) / 2.0, (region.height - 1) / 2.0);
  if (plane.level + plane.noise >= full_scale) result.flags |= spot_saturated;  // a white frame

  const double detect_threshold = options.detect_sigma * plane.noise;
  const Detection detection = detect_components(raw, plane, detect_threshold, options.hot_pixel_ratio, full_scale);
  result.hot_pixels_removed = detection.isolated_removed;
  std::vector<SpotComponent> spots;
  for (const SpotComponent& c : detection.components)
    if (c.pixels >= options.min_pixels && c.peak >= options.min_snr * plane.noise) spots.push_back(c);
  std::sort(spots.begin(), spots.end(), [](const SpotComponent& a, const SpotComponent& b) { return a.peak > b.peak; });
  result.candidates = int(spots.size());
  if (spots.empty()) return result;
  result.flags &= ~std::uint32_t(spot_none);
  if (spots.size() > 1) result.flags |= spot_multiple;
  const SpotComponent& spot = spots.front();
  result.peak = spot.peak;
  result.snr = spot.peak / plane.noise;
  result.pixels = spot.pixels;
  result.background = plane.at(spot.box.x + spot.box.width / 2.0, spot.box.y + spot.box.height / 2.0);
  if (spot.saturated) result.flags |= spot_saturated;
  const cv::Rect frame(0, 0, image.cols, image.rows);
  if (touches_edge(spot.box + region.tl(), frame)) result.flags |= spot_truncated;
  cut_by_region = touches_edge(spot.box, cv::Rect(0, 0, region.width, region.height));
  if (!result.has_centre()) return result;

  // The measuring window: the component grown by its own size plus the Gaussian's tails.
  const cv::Rect local(0, 0, region.width, region.height);
  const int grow = 3 + std::max(spot.box.width, spot.box.height) / 2;
  cv::Rect window_box = cv::Rect(spot.box.x - grow, spot.box.y - grow, spot.box.width + 2 * grow,
                                 spot.box.height + 2 * grow) & local;
  cv::Mat window;
  raw(window_box).convertTo(window, CV_32F);
  subtract_background(window, plane.shifted(window_box.x, window_box.y));
  clean_isolated_pixels(window, detect_threshold, options.hot_pixel_ratio);
  const cv::Point origin = window_box.tl() + region.tl();
  CentreEstimate centre = thresholded_centroid(window, origin, options.centroid_threshold_sigma * plane.noise);
  if (options.estimator == SpotEstimator::iterative_weighted) {
    centre = iterative_weighted_centroid(window, origin, centre);
  } else if (options.estimator == SpotEstimator::gaussian_fit) {
    const cv::Mat valid = raw(window_box) < full_scale;
    centre = gaussian_fit(window, valid, origin, centre, plane.noise);
  }
  if (!centre.converged) result.flags |= spot_fit_failed;
  result.u = centre.u;
  result.v = centre.v;
  result.size = centre.size;
  result.flux = cv::sum(window)[0];
  return result;
}

}  // namespace

std::vector<std::string> spot_flag_names(std::uint32_t flags) {
  static const std::pair<SpotFlag, const char*> names[] = {
      {spot_none, "no_spot"},   {spot_saturated, "saturated"},   {spot_truncated, "truncated"},
      {spot_multiple, "multiple_spots"}, {spot_fit_failed, "fit_failed"}, {spot_bad_frame, "bad_frame"}};
  std::vector<std::string> out;
  for (const auto& [flag, name] : names)
    if (flags & flag) out.emplace_back(name);
  return out;
}

const char* to_string(SpotEstimator estimator) {
  switch (estimator) {
    case SpotEstimator::thresholded_centroid: return "centroid";
    case SpotEstimator::iterative_weighted: return "iwc";
    case SpotEstimator::gaussian_fit: return "gaussian";
  }
  return "?";
}

SpotEstimator spot_estimator_from_string(const std::string& name) {
  for (auto e : {SpotEstimator::thresholded_centroid, SpotEstimator::iterative_weighted, SpotEstimator::gaussian_fit})
    if (name == to_string(e)) return e;
  throw Error(ErrorKind::usage, "unknown spot estimator '" + name + "' (centroid, iwc, gaussian)");
}

SpotResult find_spot(const cv::Mat& image, const SpotOptions& options) {
  check_image(image, options);
  const cv::Rect frame(0, 0, image.cols, image.rows);
  const cv::Rect roi = search_region(image, options);
  bool cut = false;
  SpotResult result = measure_region(image, roi, options, cut);
  if (roi == frame) return result;
  // ROI mode: a spot missing from the ROI or cut by its border is searched for in the whole frame.
  if (result.candidates == 0 || cut) return measure_region(image, frame, options, cut);
  return result;
}

void SpotTracker::expect_motion(double du, double dv) {
  if (last_) *last_ += cv::Point2d(du, dv);
}

SpotOptions SpotTracker::next_options() const {
  SpotOptions options = options_;
  options.predicted = last_;
  return options;
}

void SpotTracker::update(const SpotResult& result) {
  if (result.has_centre()) last_ = cv::Point2d(result.u, result.v);
  else if (result.flags & spot_none) last_.reset();
}

SpotResult SpotTracker::measure(const cv::Mat& image) {
  SpotResult result = find_spot(image, next_options());
  update(result);
  return result;
}

}  // namespace goniocal::vision
