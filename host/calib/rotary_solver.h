// The rotary-table calibration (issue 4): the published model (one unit direction per point,
// t_RC = 0) and the full model (points at measured distances share intrinsics, R_RC and t_RC),
// solved by Ceres Levenberg-Marquardt with autodiff through model/camera_model.h. Issue 15: each
// mount of the camera has its own R_RC (and t_RC), and the table's non-orthogonality and the psi
// encoder's scale (relative to phi's) are estimated where the data separate them.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "calib/observations.h"
#include "calib/result.h"

namespace goniocal::calib {

enum class ModelKind { paper, full };

// A measured distance from the table's rotation centre to a reference point. With a sigma the
// solve refines it within that prior; without one it is held.
struct DistancePrior {
  std::string point;
  double metres = 0;
  std::optional<double> sigma_m;
};
// Parses "ID=METRES" or "ID=METRES+-SIGMA"; throws Error(usage) naming the text.
DistancePrior parse_distance_prior(const std::string& text);

// Which table errors a solve may estimate. `automatic`: those the data separate from the camera
// (the degeneracy test), the rest held at 0; otherwise exactly the listed ones (refused with
// Error(solve_failed) when the data cannot separate one).
struct TableErrorChoice {
  bool automatic = true;
  bool nonorthogonality = false;
  bool encoder_scale = false;
};
// Parses --table-errors: "auto", "none" or a comma list of nonorthogonality, encoder-scale.
TableErrorChoice parse_table_errors(const std::string& text);

struct SolveOptions {
  ModelKind model = ModelKind::paper;
  std::vector<DistancePrior> distances;
  bool robust = false;          // Cauchy first pass, then iterative k-sigma rejection
  double reject_k_sigma = 4.3;  // |residual| / sigma beyond which an observation is rejected
  bool compute_covariance = true;
  // b1 is nearly degenerate with ax; it is freed only if the data separate them (|corr| below this).
  double b1_max_correlation = 0.999;
  bool allow_b1 = true;         // false: hold b1 at 0 without trying
  // The centroid noise per coordinate when known (e.g. for the Cramer-Rao bound); by default it
  // is estimated as sigma^2 = SSR / (m - n).
  std::optional<double> known_sigma_px;
  TableErrorChoice table_errors;
  // A table error is estimated only if its multiple correlation with the other parameters is below this.
  double table_max_correlation = 0.999;
};

// Solves; throws Error(solve_failed) when the data cannot determine the model, Error(usage)
// for contradictory options (e.g. the full model from one distance).
CalibrationResult solve_rotary(const ObservationSet& set, const CameraSpec& camera, const SolveOptions& options);

// Predicted pixel of an observation under a result (the same model the solver uses).
bool predict_observation(const CalibrationResult& result, const Observation& o, double uv[2]);

}  // namespace goniocal::calib
