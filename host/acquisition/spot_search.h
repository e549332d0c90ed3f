// Where the LED's spot will be: predicted from the table angles once one spot was seen, or
// searched for tile by tile across the sensor when nothing predicts it.
#pragma once

#include <Eigen/Core>
#include <optional>
#include <vector>

#include "acquisition/plan.h"
#include "model/camera_model.h"

namespace goniocal::acquisition {

// The spot's expected position for table angles, from the nominal camera and the LED direction
// seen at zero, corrected by how far off the last prediction was. Accurate to a few pixels,
// which is all a camera-side ROI needs.
class SpotPredictor {
 public:
  explicit SpotPredictor(const Plan& plan);

  bool ready() const { return ray_.has_value(); }
  void reset() {
    ray_.reset();
    clear_correction();
  }
  void clear_correction() { correction_ = Eigen::Vector2d::Zero(); }

  // The LED's direction from its spot at table angles (psi, phi): the ray, turned back to zero.
  void learn(double psi_deg, double phi_deg, double u, double v);
  std::optional<Eigen::Vector2d> nominal(double psi_deg, double phi_deg) const;
  std::optional<Eigen::Vector2d> predict(double psi_deg, double phi_deg) const;
  // The spot was seen at (u, v): later predictions are corrected by this one's error.
  void observed(double psi_deg, double phi_deg, double u, double v);

 private:
  model::Intrinsics nominal_;
  std::optional<Eigen::Vector3d> ray_;  // LED direction in the camera frame at zero, R_RC ~ I
  Eigen::Vector2d correction_ = Eigen::Vector2d::Zero();
};

struct TileCentre {
  double x = 0, y = 0;
};

// Where to look when nothing predicts the spot: the centres of camera-side tiles of `tile`
// pixels, from the sensor's centre outwards. Whole 4-megapixel frames would not survive a loaded
// GigE link; tiles of a quarter do.
std::vector<TileCentre> search_tiles(int width, int height, int tile);

}  // namespace goniocal::acquisition
