// THE camera model of goniocal: the rotary-table method's pinhole + distortion model (issue 4),
// in one place, templated on the scalar so Ceres Jets flow through the same code the rest of the
// program uses. Conventions (see docs/conventions.md, pinned by tests/solver/conventions_test):
//   - Parameter order, stated once: kIntrinsicNames = ax ay u0 v0 k1 k2 k3 p1 p2 b1 b2.
//   - Camera frame: X right, Y down, Z forward (optical axis); pixels: u right, v down, the centre
//     of the top-left pixel is (0, 0) (OpenCV), so the image centre is ((W-1)/2, (H-1)/2).
//   - x_n = X/Z, y_n = Y/Z, r^2 = x_n^2 + y_n^2;
//     dx = x_n (k1 r^2 + k2 r^4 + k3 r^6) + p1 (r^2 + 2 x_n^2) + 2 p2 x_n y_n + b1 x_n + b2 y_n
//     dy = y_n (k1 r^2 + k2 r^4 + k3 r^6) + 2 p1 x_n y_n + p2 (r^2 + 2 y_n^2)
//     u = u0 + ax (x_n + dx),  v = v0 + ay (y_n + dy).
//   - Table: outer angle psi, inner angle phi (radians here, degrees in files);
//     R_i = Ry(phi) Rx(psi), Ry(a) = [[c,0,-s],[0,1,0],[s,0,c]], Rx(a) = [[1,0,0],[0,c,s],[0,-s,c]];
//     a reference point seen by the camera: p_C = R_RC R_i p_R0 + t_RC.
//
// API (stable; used by calib/, report/, chessboard/):
//   Intrinsic / kIntrinsicCount / kIntrinsicNames / intrinsic_index(name)
//   Intrinsics (std::array<double, 11>) and nominal_intrinsics(W, H, pitch_um, focal_mm)
//   distort<T>(intr, xn, yn, &xd, &yd)            normalized -> distorted normalized
//   project<T>(intr, p_camera, uv) -> bool         camera frame -> pixel (false behind camera)
//   table_rotation<T>(psi_rad, phi_rad) -> Matrix3  R_i (inner_axis_rotation(phi) outer_axis_rotation(psi))
//   table_to_camera<T>(R_RC, psi, phi, p_R0[, t_RC])  p_C = R_RC R_i p_R0 + t_RC (R_RC: matrix or quaternion)
//   rotation_xyz_deg(angles)                       Rz(z) Ry(y) Rx(x) from degrees (simulated poses)
//   unproject(intr, u, v, &ray) -> bool            pixel -> unit ray (iterative inverse)
// OpenCV's model, for the exports and the renderer: model/opencv_model.h; angle units: model/angles.h.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>
#include <cmath>
#include <optional>
#include <string_view>

#include "model/angles.h"

namespace goniocal::model {

enum Intrinsic : int { ax = 0, ay, u0, v0, k1, k2, k3, p1, p2, b1, b2 };
inline constexpr int kIntrinsicCount = 11;
inline constexpr std::array<std::string_view, kIntrinsicCount> kIntrinsicNames = {
    "ax", "ay", "u0", "v0", "k1", "k2", "k3", "p1", "p2", "b1", "b2"};

// Index of a parameter by its name, or nullopt.
inline std::optional<int> intrinsic_index(std::string_view name) {
  for (int i = 0; i < kIntrinsicCount; ++i) {
    if (kIntrinsicNames[static_cast<size_t>(i)] == name) return i;
  }
  return std::nullopt;
}

using Intrinsics = std::array<double, kIntrinsicCount>;

// The method's initial values: principal point at the image centre, a = f / pitch, no distortion.
inline Intrinsics nominal_intrinsics(int width, int height, double pixel_pitch_um, double focal_mm) {
  Intrinsics in{};
  in[ax] = focal_mm * 1000.0 / pixel_pitch_um;
  in[ay] = in[ax];
  in[u0] = (width - 1) / 2.0;
  in[v0] = (height - 1) / 2.0;
  return in;
}

// Normalized undistorted (xn, yn) -> normalized distorted (xn + dx, yn + dy).
template <typename T>
void distort(const T* intr, const T& xn, const T& yn, T* xd, T* yd) {
  const T r2 = xn * xn + yn * yn;
  const T radial = r2 * (intr[k1] + r2 * (intr[k2] + r2 * intr[k3]));
  const T dx = xn * radial + intr[p1] * (r2 + T(2) * xn * xn) + T(2) * intr[p2] * xn * yn +
               intr[b1] * xn + intr[b2] * yn;
  const T dy = yn * radial + T(2) * intr[p1] * xn * yn + intr[p2] * (r2 + T(2) * yn * yn);
  *xd = xn + dx;
  *yd = yn + dy;
}

// Camera-frame point -> pixel. Returns false (uv untouched) for points not in front of the camera.
template <typename T>
bool project(const T* intr, const T* p_camera, T* uv) {
  if (!(p_camera[2] > T(0))) return false;
  const T xn = p_camera[0] / p_camera[2];
  const T yn = p_camera[1] / p_camera[2];
  T xd, yd;
  distort(intr, xn, yn, &xd, &yd);
  uv[0] = intr[u0] + intr[ax] * xd;
  uv[1] = intr[v0] + intr[ay] * yd;
  return true;
}

// Ry(phi), the inner axis' rotation, and Rx(psi), the outer axis'.
template <typename T>
Eigen::Matrix<T, 3, 3> inner_axis_rotation(const T& phi) {
  using std::cos;
  using std::sin;
  Eigen::Matrix<T, 3, 3> ry;
  const T c = cos(phi), s = sin(phi);
  ry << c, T(0), -s, T(0), T(1), T(0), s, T(0), c;
  return ry;
}
template <typename T>
Eigen::Matrix<T, 3, 3> outer_axis_rotation(const T& psi) {
  using std::cos;
  using std::sin;
  Eigen::Matrix<T, 3, 3> rx;
  const T c = cos(psi), s = sin(psi);
  rx << T(1), T(0), T(0), T(0), c, s, T(0), -s, c;
  return rx;
}

// R_i = Ry(phi) Rx(psi): rotates table-frame coordinates at zero into the frame at (psi, phi).
template <typename T>
Eigen::Matrix<T, 3, 3> table_rotation(const T& psi, const T& phi) {
  return inner_axis_rotation(phi) * outer_axis_rotation(psi);
}

// p_C = R_RC R_i p_R0: a point given in the table frame at zero, seen by the camera with the table
// at (psi, phi) radians. `r_rc` is R_RC as a 3x3 matrix or an Eigen quaternion (the solver's).
template <typename T, typename Rotation>
Eigen::Matrix<T, 3, 1> table_to_camera(const Rotation& r_rc, const T& psi, const T& phi,
                                       const Eigen::Matrix<T, 3, 1>& p_r0) {
  return r_rc * (table_rotation<T>(psi, phi) * p_r0);
}
// ... + t_RC, the table's rotation centre in camera coordinates (the full model).
template <typename T, typename Rotation>
Eigen::Matrix<T, 3, 1> table_to_camera(const Rotation& r_rc, const T& psi, const T& phi,
                                       const Eigen::Matrix<T, 3, 1>& p_r0, const Eigen::Matrix<T, 3, 1>& t_rc) {
  Eigen::Matrix<T, 3, 1> p = table_to_camera<T>(r_rc, psi, phi, p_r0);
  p += t_rc;
  return p;
}

// Rz(z) Ry(y) Rx(x) of the angles in degrees (right-handed, active): how simulations and the
// emulator state R_RC and a board's orientation.
inline Eigen::Matrix3d rotation_xyz_deg(const Eigen::Vector3d& angles_deg) {
  return (Eigen::AngleAxisd(angles_deg.z() * kDegToRad, Eigen::Vector3d::UnitZ()) *
          Eigen::AngleAxisd(angles_deg.y() * kDegToRad, Eigen::Vector3d::UnitY()) *
          Eigen::AngleAxisd(angles_deg.x() * kDegToRad, Eigen::Vector3d::UnitX()))
      .toRotationMatrix();
}

// Pixel -> unit ray in the camera frame, by Gauss-Newton on the distortion (the forward model is
// the only definition; this merely inverts it). False when it does not converge to 1e-12.
inline bool unproject(const Intrinsics& intr, double u, double v, Eigen::Vector3d* ray) {
  const double xd = (u - intr[u0]) / intr[ax];
  const double yd = (v - intr[v0]) / intr[ay];
  double x = xd, y = yd;
  for (int iteration = 0; iteration < 50; ++iteration) {
    double fx, fy;
    distort(intr.data(), x, y, &fx, &fy);
    const double ex = fx - xd, ey = fy - yd;
    if (std::hypot(ex, ey) < 1e-13) {
      *ray = Eigen::Vector3d(x, y, 1.0).normalized();
      return true;
    }
    // 2x2 Jacobian by central differences: the distortion is a low-order polynomial.
    const double h = 1e-7;
    double fxp, fyp, fxm, fym, gxp, gyp, gxm, gym;
    distort(intr.data(), x + h, y, &fxp, &fyp);
    distort(intr.data(), x - h, y, &fxm, &fym);
    distort(intr.data(), x, y + h, &gxp, &gyp);
    distort(intr.data(), x, y - h, &gxm, &gym);
    const double j00 = (fxp - fxm) / (2 * h), j10 = (fyp - fym) / (2 * h);
    const double j01 = (gxp - gxm) / (2 * h), j11 = (gyp - gym) / (2 * h);
    const double det = j00 * j11 - j01 * j10;
    if (!(std::abs(det) > 1e-12)) return false;
    x -= (j11 * ex - j01 * ey) / det;
    y -= (-j10 * ex + j00 * ey) / det;
    if (!std::isfinite(x) || !std::isfinite(y)) return false;
  }
  double fx, fy;
  distort(intr.data(), x, y, &fx, &fy);
  if (std::hypot(fx - xd, fy - yd) > 1e-12) return false;
  *ray = Eigen::Vector3d(x, y, 1.0).normalized();
  return true;
}

}  // namespace goniocal::model
