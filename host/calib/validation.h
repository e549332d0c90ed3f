// Checking a calibration against data it did not see, and against another calibration.
#pragma once

#include <Eigen/Core>

#include "calib/rotary_solver.h"

namespace goniocal::calib {

// The method's four interleaved subsets (alternate table positions in psi and in phi: for the
// 25x25 grid 169/156/156/144 observations), each fitted alone (the per-group table, mean and
// standard deviation, like the published Table 1), and each predicted by a fit on the other three
// (held-out residual in px and arcsec, per coordinate; with options.robust the held-out positions
// beyond k sigma are left out as the fit leaves out its own). Interleaved subsets share every geometric
// bias of the grid, so they measure noise, not accuracy.
CrossValidation cross_validate(const ObservationSet& set, const CameraSpec& camera, const SolveOptions& options);

// The paper model fitted to each reference point alone (points need a --distance to be placed on
// the distance axis; others are skipped). Empty for a single point.
std::vector<PointFit> per_point_paper_fits(const ObservationSet& set, const CameraSpec& camera,
                                           const SolveOptions& options);

// Two calibrations compared by what they do: pixels over a's calibrated field are unprojected by
// both, the best rotation between the two ray bundles is removed (a different R_RC is no error of
// the camera), and the rotated rays are projected by b back onto the image.
struct ProjectionComparison {
  size_t n_samples = 0;
  double rms_px = 0;           // per pixel, Euclidean
  double max_px = 0;
  double rotation_arcsec = 0;  // angle of the removed rotation
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();  // rays of a -> rays of b
};
ProjectionComparison compare_by_projection(const CalibrationResult& a, const CalibrationResult& b);

}  // namespace goniocal::calib
