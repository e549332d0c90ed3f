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

// When a calibration is a failure rather than a poor result: residuals far above any centroid or
// corner noise (RMS per coordinate above kFailedResidualRmsPx, ~30x the published spot noise of
// 0.06 px), a principal point outside the image, a focal length (ax or ay) more than
// kFailedFocalDeviation away from the nominal focal_mm / pixel_pitch_um (when both are known), or
// a solver that did not converge. Empty when none applies; otherwise one reason per entry.
inline constexpr double kFailedResidualRmsPx = 2.0;
inline constexpr double kFailedFocalDeviation = 0.2;
std::vector<std::string> calibration_failures(const CalibrationResult& result);

// The same camera described at another image size (binning, a resized image): pixel coordinates
// scale about the image's outer edge (u' + 0.5 = s (u + 0.5)), so ax, u0 scale with the width
// and ay, v0 with the height; the distortion terms, on normalized coordinates, stay. Residual
// pixels scale too. Throws Error(bad_input) when either size is unknown (0).
CalibrationResult rescaled(const CalibrationResult& result, int width, int height);

}  // namespace goniocal::calib
