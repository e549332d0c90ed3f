// The real two-axis table (issue 15): its geometry errors and what they do to a reference point.
// Conventions (docs/conventions.md "Table errors", pinned by tests/solver/conventions_test):
//   - Non-orthogonality delta: R_i = Ry(phi) N(delta) Rx(psi), N(d) = [[c,-s,0],[s,c,0],[0,0,1]],
//     so the outer (psi) axis is N(delta) x = (cos d, sin d, 0) in table coordinates at phi = 0.
//   - Encoders: the true angle of an axis from its reading r (radians):
//       theta = r (1 + scale) + ecc1 sin(r + ecc1_phase) + ecc2 sin(2 r + ecc2_phase)
//   - Wobble: the inner axis tilts by w about the horizontal axis (cos(phi + phase), 0,
//     sin(phi + phase)), applied between Ry(phi) and N(delta).
//   - Axis offset: the outer axis passes through (0, 0, offset) (metres, table frame at zero)
//     instead of the rotation centre: the axes miss each other by |offset|.
//   The full transform: p_T = Ry(phi) W(phi) N(delta) [Rx(psi) (p_R0 - c) + c], c = (0, 0, offset).
//
// API: TableErrors (all zero = the ideal table of the published model)
//   nonorthogonality<T>(delta) -> N          table_rotation<T>(psi, phi, delta) -> Ry N Rx
//   true_angle(axis, reading) / encoder_reading(axis, true angle)   (inverse of each other)
//   table_point(errors, psi_reading, phi_reading, p_R0) -> p_T
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cmath>

#include "model/camera_model.h"

namespace goniocal::model {

struct EncoderErrors {
  double scale = 0;                          // relative (1e-6 = 1 ppm)
  double ecc1_rad = 0, ecc1_phase_rad = 0;   // once per revolution
  double ecc2_rad = 0, ecc2_phase_rad = 0;   // twice per revolution
};

struct TableErrors {
  double nonorthogonality_rad = 0;
  EncoderErrors psi, phi;
  double wobble_rad = 0, wobble_phase_rad = 0;
  double axis_offset_m = 0;
};

// N(delta): rotation by delta about the table's z axis.
template <typename T>
Eigen::Matrix<T, 3, 3> nonorthogonality(const T& delta) {
  using std::cos;
  using std::sin;
  Eigen::Matrix<T, 3, 3> n;
  const T c = cos(delta), s = sin(delta);
  n << c, -s, T(0), s, c, T(0), T(0), T(0), T(1);
  return n;
}

// R_i = Ry(phi) N(delta) Rx(psi).
template <typename T>
Eigen::Matrix<T, 3, 3> table_rotation(const T& psi, const T& phi, const T& delta) {
  return inner_axis_rotation(phi) * nonorthogonality(delta) * outer_axis_rotation(psi);
}

inline double true_angle(const EncoderErrors& e, double reading) {
  return reading * (1 + e.scale) + e.ecc1_rad * std::sin(reading + e.ecc1_phase_rad) +
         e.ecc2_rad * std::sin(2 * reading + e.ecc2_phase_rad);
}

// The reading an encoder with these errors gives at a true angle (fixed point: the error's slope
// is tiny, so each iteration gains about five digits).
inline double encoder_reading(const EncoderErrors& e, double angle) {
  double reading = angle;
  for (int k = 0; k < 6; ++k) reading += angle - true_angle(e, reading);
  return reading;
}

// The reference point in table coordinates at readings (psi, phi); p_R0 in metres (or a unit
// direction when the axis offset is zero).
inline Eigen::Vector3d table_point(const TableErrors& t, double psi_reading, double phi_reading, const Eigen::Vector3d& p_r0) {
  const double psi = true_angle(t.psi, psi_reading), phi = true_angle(t.phi, phi_reading);
  if (t.wobble_rad == 0 && t.axis_offset_m == 0) return table_rotation(psi, phi, t.nonorthogonality_rad) * p_r0;
  const Eigen::Vector3d c(0, 0, t.axis_offset_m);
  const Eigen::Vector3d tilt_axis(std::cos(phi + t.wobble_phase_rad), 0, std::sin(phi + t.wobble_phase_rad));
  const Eigen::Matrix3d wobble = Eigen::AngleAxisd(t.wobble_rad, tilt_axis).toRotationMatrix();
  return inner_axis_rotation(phi) * wobble * nonorthogonality(t.nonorthogonality_rad) *
         (outer_axis_rotation(psi) * (p_r0 - c) + c);
}

}  // namespace goniocal::model
