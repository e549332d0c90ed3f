// Finds the one light spot (the LED) in a frame and measures its sub-pixel centre.
// Conventions: pixel centres at integer coordinates, u to the right, v down, units pixels/DN.
// Steps: robust background plane (level and slope) and noise; isolated hot pixels and cosmic-ray
// hits removed; components above a threshold; one accepted spot measured by the chosen estimator.
#pragma once

#include <cstdint>
#include <opencv2/core.hpp>
#include <optional>
#include <string>
#include <vector>

namespace goniocal::vision {

// Why a spot's centre cannot be trusted (or is missing). A bit set.
enum SpotFlag : std::uint32_t {
  spot_ok = 0,
  spot_none = 1u << 0,       // no component reached the minimum SNR (dark, flat or white frame)
  spot_saturated = 1u << 1,  // some spot pixel (or the background) sits at full scale
  spot_truncated = 1u << 2,  // the spot touches the frame edge: its centre would be biased
  spot_multiple = 1u << 3,   // more than one spot above the minimum SNR: which one is the LED?
  spot_fit_failed = 1u << 4, // the refining estimator did not converge (centroid kept)
  spot_bad_frame = 1u << 5,  // the frame was not measured: wrong size or format for this stream
};

// Names of the set flags, e.g. {"saturated", "truncated"}; empty when none.
std::vector<std::string> spot_flag_names(std::uint32_t flags);

enum class SpotEstimator {
  thresholded_centroid,  // the method's: background-subtracted intensity-weighted centroid over a threshold
  iterative_weighted,    // Gaussian-weighted centroid iterated to a fixed point
  gaussian_fit,          // least-squares fit of a pixel-integrated circular Gaussian + offset
};
const char* to_string(SpotEstimator estimator);
SpotEstimator spot_estimator_from_string(const std::string& name);  // throws Error(usage)

struct SpotOptions {
  SpotEstimator estimator = SpotEstimator::gaussian_fit;
  int full_scale = 0;                // saturation level in DN; 0 = the container's maximum
  double detect_sigma = 5.0;         // pixel threshold for detection, in background-noise sigmas
  double min_snr = 10.0;             // a spot's peak above background, in noise sigmas
  double centroid_threshold_sigma = 3.0;  // threshold of the thresholded centroid, sigmas
  int min_pixels = 3;                // smaller components are hot pixels or cosmic-ray hits
  double hot_pixel_ratio = 0.15;     // a pixel whose brightest neighbour is below this fraction
                                     // of its excess is an isolated hot pixel
  // ROI mode: search only a square of this half-width around the predicted centre.
  std::optional<cv::Point2d> predicted;
  int search_radius = 32;
};

struct SpotResult {
  double u = 0.0, v = 0.0;       // centre, pixels; NaN unless has_centre()
  double peak = 0.0;             // brightest spot pixel above background, DN
  double snr = 0.0;              // peak / background noise
  double size = 0.0;             // Gaussian-sigma-equivalent RMS radius, pixels
  double flux = 0.0;             // summed signal above background, DN
  double background = 0.0;       // background level at the centre, DN
  double noise = 0.0;            // background noise, DN rms
  int pixels = 0;                // pixels above the detection threshold
  int candidates = 0;            // components that passed the SNR test
  int hot_pixels_removed = 0;
  std::uint32_t flags = spot_none;
  cv::Rect searched;             // the region that was searched

  bool has_centre() const { return (flags & (spot_none | spot_multiple | spot_truncated | spot_bad_frame)) == 0; }
  bool usable() const { return (flags & ~std::uint32_t(spot_fit_failed)) == 0; }
};

// Measures the spot in an 8- or 16-bit single-channel image. Throws Error(bad_input) for an
// empty image or another format. With options.predicted, only the ROI around it is searched.
SpotResult find_spot(const cv::Mat& image, const SpotOptions& options = {});

// Tracks the spot over a sequence: searches the ROI around the last (or an externally
// predicted) position; find_spot itself falls back to the whole frame when the spot is not found
// there. Not thread-safe; the frame pipeline calls next_options()/update() under its own lock and
// measures outside it.
class SpotTracker {
 public:
  explicit SpotTracker(SpotOptions options = {}) : options_(std::move(options)) {}
  // Shift the next prediction by the expected image motion (from the table's move), pixels.
  void expect_motion(double du, double dv);
  void forget() { last_.reset(); }
  SpotOptions next_options() const;        // the options with the ROI prediction filled in
  void update(const SpotResult& result);   // a centre moves the ROI; a frame without spot clears it
  SpotResult measure(const cv::Mat& image);  // find_spot(image, next_options()) then update()
  const std::optional<cv::Point2d>& last() const { return last_; }

 private:
  SpotOptions options_;
  std::optional<cv::Point2d> last_;
};

}  // namespace goniocal::vision
