// A calibration result as every goniocal solver hands it out (rotary table: issue 4; chessboard /
// Zhang: issue 7), its RESULT.json form, and the exports other tools read.
//
// API (stable; reuse it rather than writing another result format):
//   CalibrationResult                     fill what your solver knows; leave the rest empty/NaN
//   calib/writer.h write_calibration()    THE way to write a result: RESULT.json stamped with its
//                                         provenance, the exports and the report, for every command
//   result_to_json(r) / result_from_json(text, where)     RESULT.json text <-> struct
//   write_result_json(path, r) / read_result_json(path)   atomically written; errors name the file
//   fit_opencv_model(r)                   the nearest OpenCV 5-coefficient model of r's model,
//                                         fitted over the calibrated field, with its error stated
//   export_opencv_yaml(r, fit, path)      OpenCV FileStorage YAML: camera_matrix,
//                                         distortion_coefficients, image_width, image_height
//   export_mrcal_cameramodel(r, fit, path)  mrcal .cameramodel, LENSMODEL_OPENCV8 (k4..k6 = 0), with
//                                         valid_intrinsics_region = observed_region(r)
// Every RESULT.json key, with its unit: docs/result-format.md (tests/solver/result_format_test.cpp
// fails when the writer emits a key the document does not name). A new key: add it to
// result_to_json / result_from_json and to the document.
#pragma once

#include <Eigen/Core>
#include <array>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "model/camera_model.h"
#include "model/table_model.h"

namespace goniocal::calib {

struct CameraSpec {
  int width = 0;
  int height = 0;
  double pixel_pitch_um = 0;
  double focal_mm = 0;
};

struct ReferencePointResult {
  std::string id;
  Eigen::Vector3d direction = Eigen::Vector3d::UnitZ();  // unit vector p_R0 / |p_R0|, table frame
  std::optional<double> distance_m;                      // |p_R0| where known (full model)
  std::optional<double> distance_std_m;
};

// One observation's fit: `du`, `dv` are predicted minus observed, in pixels. For chessboard
// results `point` holds "view:corner" and psi/phi are NaN.
struct ObservationResidual {
  std::string point;
  double psi_deg = 0, phi_deg = 0;
  double u = 0, v = 0;
  double du = 0, dv = 0;
  bool rejected = false;
  int mount = 0;
};

// The table's geometry (issue 15). `errors` is what predictions apply (zero where not estimated);
// a solve estimates at most the non-orthogonality and the psi encoder's scale relative to phi's.
struct TableResult {
  model::TableErrors errors;
  bool nonorthogonality_estimated = false;
  bool encoder_scale_estimated = false;
  double nonorthogonality_std_arcsec = std::nan("");
  double encoder_scale_psi_std_ppm = std::nan("");
  bool is_truth = false;  // a ground truth: every error is known and written
};

// One mount of the camera on the table: its own table-to-camera transform.
struct MountResult {
  int mount = 0;
  Eigen::Matrix3d R_rc = Eigen::Matrix3d::Identity();
  std::optional<Eigen::Vector3d> t_rc_mm;
};

// The four-interleaved-subset table (the method's Table 1) and a held-out check.
struct CrossValidationGroup {
  std::string name;  // "psi even / phi even" ...
  size_t n_observations = 0;
  model::Intrinsics intrinsics{};
  double rms_px = 0;             // the group's own fit, per coordinate
  double heldout_rms_px = 0;     // this group predicted by the fit on the other three
  double heldout_rms_arcsec = 0;
};
struct CrossValidation {
  std::vector<CrossValidationGroup> groups;
  model::Intrinsics mean{}, std_dev{};
  // Extrapolation: fitted on the positions within 2/3 of the largest |psi| and |phi|, the outer
  // ring predicted (what interleaved subsets cannot show: how the distortion model extrapolates).
  size_t outer_ring_n = 0;
  double outer_ring_rms_px = 0;
  double outer_ring_rms_arcsec = 0;
};

// The published model fitted to one reference point alone: with points at several distances this
// shows the focal length drifting with distance when t_RC is ignored.
struct PointFit {
  std::string point;
  double distance_m = 0;
  model::Intrinsics intrinsics{};
  model::Intrinsics std{};
};

struct SolverStats {
  int iterations = 0;
  double final_cost = 0;
  bool converged = false;
  double seconds = 0;
};

// One file the calibration read: `role` is "observations", "journal", "image", "plan", ...
struct InputFile {
  std::string role;
  std::string path;    // as given (relative paths stay relative)
  std::string sha256;  // lowercase hex of the file's bytes
  uintmax_t bytes = 0;
};

// What makes a RESULT.json traceable: which goniocal wrote it, when, from what command and inputs.
// calib::write_calibration fills the build, time and command line; callers add the inputs.
struct Provenance {
  std::string goniocal_version, git_commit, build_date;
  std::string created_utc;                // ISO 8601, e.g. 2026-12-16T15:40:24Z
  std::vector<std::string> command_line;  // argv, unquoted
  std::vector<InputFile> inputs;
};

inline constexpr const char* kResultFormat = "goniocal-result";
inline constexpr int kResultFormatVersion = 1;

struct CalibrationResult {
  std::string model;  // "paper", "full", "zhang", ...
  // "ok", or "failed" for a calibration kept with --keep-failed; `failure` says why.
  std::string status = "ok";
  std::vector<std::string> failure;
  Provenance provenance;
  CameraSpec camera;
  model::Intrinsics intrinsics{};
  model::Intrinsics std{};         // NaN where held or unknown
  std::vector<std::string> held;   // intrinsic names held fixed, e.g. {"b1"}
  // Where std is chosen from more than one estimate (chessboard): each of them, and which rule
  // gave std (e.g. "jackknife over views"). Empty / absent for the rotary-table solvers.
  std::optional<model::Intrinsics> std_covariance, std_jackknife;
  std::string std_method;
  Eigen::Matrix3d R_rc = Eigen::Matrix3d::Identity();
  std::optional<Eigen::Vector3d> t_rc_mm, t_rc_std_mm;
  std::vector<ReferencePointResult> points;
  double rms_u_px = 0, rms_v_px = 0;  // per coordinate, over accepted observations
  double angular_rms_arcsec = 0;      // the residual RMS as an angle, per coordinate
  double predicted_angular_error_arcsec = 0;  // RMS over the field, common rotation removed
  size_t n_observations = 0;  // accepted + rejected
  size_t n_rejected = 0;
  std::vector<std::string> warnings;
  std::vector<std::string> correlation_names;
  Eigen::MatrixXd correlation;  // of the free parameters named in correlation_names
  SolverStats solver;
  std::vector<ObservationResidual> residuals;
  std::optional<CrossValidation> cross_validation;
  std::vector<PointFit> per_point_fits;  // paper model per point, for multi-distance sets
  std::string source;
  TableResult table;
  int n_mounts = 1;
  std::vector<MountResult> mounts;  // every mount when there are several; empty for one
};

// The part of the image the calibration saw: the observations' bounding box, or the whole
// image when the result carries no residuals. Exports and comparisons sample it.
struct PixelBox {
  double u_min = 0, u_max = 0, v_min = 0, v_max = 0;
};
PixelBox calibrated_field(const CalibrationResult& result);
// Where the data reached: the convex hull of the accepted observations' pixels (u, v), closed
// (the last vertex repeats the first), the form of mrcal's valid_intrinsics_region.
// Empty when fewer than three observations span an area. Exports and the report's maps use it.
std::vector<std::array<double, 2>> observed_region(const CalibrationResult& result);

std::string result_to_json(const CalibrationResult& result);
// `where` names the text's origin in error messages; throws Error(bad_input) naming the key.
CalibrationResult result_from_json(std::string_view text, const std::string& where);
void write_result_json(const std::filesystem::path& path, const CalibrationResult& result);
CalibrationResult read_result_json(const std::filesystem::path& path);

// The OpenCV model (fx, fy, cx, cy, k1, k2, p1, p2, k3) closest to the goniocal model over the
// calibrated field. It cannot hold b1 (x-only scale) or b2 (skew-like term), and its p1/p2 are the
// goniocal p2/p1; the fit absorbs what it can and states the rest as the projection error.
struct OpenCvFit {
  double fx = 0, fy = 0, cx = 0, cy = 0;
  std::array<double, 5> distortion{};  // OpenCV order k1 k2 p1 p2 k3
  double rms_error_px = 0;   // over a grid of the calibrated field
  double max_error_px = 0;
  std::string note;          // what the format cannot hold (and `extrapolation`, when set)
  // Empty, or the warning that the observations covered too little of the image (under half of
  // it): beyond observed_region() the exported polynomial is extrapolated.
  std::string extrapolation;
};
OpenCvFit fit_opencv_model(const CalibrationResult& result);
void export_opencv_yaml(const CalibrationResult& result, const OpenCvFit& fit,
                        const std::filesystem::path& path);
void export_mrcal_cameramodel(const CalibrationResult& result, const OpenCvFit& fit,
                              const std::filesystem::path& path);

}  // namespace goniocal::calib
