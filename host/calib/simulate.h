// Simulated rotary-table runs: a known camera, table pose, reference points and noise produce
// observations and a ground truth (in RESULT.json form, model "truth"). Tests, benchmarks and the
// demo use it.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "calib/observations.h"
#include "calib/result.h"

namespace goniocal::calib {

// The camera of the published experiment (its Table 1 means; b1 = 0 since it is degenerate with ax).
model::Intrinsics published_intrinsics();
CameraSpec published_camera();  // 2048x2048, 5.5 um, 25 mm

struct SimulatedPoint {
  std::string id;
  double distance_m = 3.75;                                  // from the table's rotation centre
  Eigen::Vector3d direction = Eigen::Vector3d(0.002, -0.001, 1).normalized();  // table frame at zero
};

struct AngleGrid {
  double min_deg = -12, max_deg = 12, step_deg = 1;
  std::vector<double> values() const;
  size_t count() const;  // values().size(), without making them; throws as values() does
};

struct SimulationConfig {
  CameraSpec camera = published_camera();
  model::Intrinsics intrinsics = published_intrinsics();
  Eigen::Vector3d rotation_deg{0.2, -0.3, 0.1};  // R_RC = Rz Ry Rx of these
  Eigen::Vector3d t_rc_mm{0, 0, 0};
  std::vector<SimulatedPoint> points{SimulatedPoint{"L1"}};
  AngleGrid psi, phi;
  double noise_px = 0.06;            // per coordinate, Gaussian
  double encoder_noise_arcsec = 0;   // per axis, Gaussian, on the reported angles
  int outliers = 0;                  // observations displaced by 3..10 px
  uint64_t seed = 1;
  // Called after each outer-axis row with the grid positions done and their total.
  std::function<void(size_t done, size_t total)> progress;
  // Issue 15: the table's geometry errors (the grid holds the encoder readings) and the camera's
  // mounts, each rolled about the optical axis (clockwise seen from behind):
  // R_RC(mount) = Rz(roll)^T R_RC, t_RC(mount) = Rz(roll)^T t_RC; mount k gets id k.
  model::TableErrors table;
  std::vector<double> mount_roll_deg{0.0};
};

// R_RC of a camera rolled by `roll_deg` about its optical axis from `r_rc`.
Eigen::Matrix3d rolled_mount(const Eigen::Matrix3d& r_rc, double roll_deg);

struct Simulation {
  std::vector<Observation> observations;
  CalibrationResult truth;
  size_t n_outside_image = 0;
};

Simulation simulate(const SimulationConfig& config);
// Points "P<k>" at the given distances, spread across the field so their spots do not coincide.
std::vector<SimulatedPoint> points_at_distances(const std::vector<double>& distances_m);

}  // namespace goniocal::calib
