// OpenCV's camera model (cv::projectPoints with the five coefficients k1 k2 p1 p2 k3), beside
// goniocal's own (camera_model.h) and templated the same way: what the OpenCV and mrcal exports
// write, what the chessboard renderer's PinholeCamera images through, what calibrateCamera
// returns. Parameter order, OpenCV's, stated once: kParamNames = fx fy cx cy k1 k2 p1 p2 k3.
//   x_n = X/Z, y_n = Y/Z, r^2 = x_n^2 + y_n^2, radial = 1 + k1 r^2 + k2 r^4 + k3 r^6
//   x_d = x_n radial + 2 p1 x_n y_n + p2 (r^2 + 2 x_n^2)
//   y_d = y_n radial + p1 (r^2 + 2 y_n^2) + 2 p2 x_n y_n
//   u = cx + fx x_d,  v = cy + fy y_d
// OpenCV's p1 multiplies (r^2 + 2 y_n^2) in y: it is goniocal's p2, and OpenCV's p2 is goniocal's
// p1. from_goniocal / to_goniocal are the one place that swaps them. OpenCV has no b1 or b2.
#pragma once

#include <Eigen/Core>
#include <array>
#include <cmath>
#include <string_view>

#include "model/camera_model.h"

namespace goniocal::model::opencv {

enum Param : int { fx = 0, fy, cx, cy, k1, k2, p1, p2, k3 };
inline constexpr int kParamCount = 9;
inline constexpr std::array<std::string_view, kParamCount> kParamNames = {"fx", "fy", "cx", "cy", "k1",
                                                                          "k2", "p1", "p2", "k3"};
using Params = std::array<double, kParamCount>;
using Distortion = std::array<double, 5>;  // OpenCV's distCoeffs order: k1 k2 p1 p2 k3

// Normalized undistorted (x, y) -> normalized distorted (x_d, y_d).
template <typename T>
void distort(const T* q, const T& x, const T& y, T* xd, T* yd) {
  const T r2 = x * x + y * y;
  const T radial = T(1) + r2 * (q[k1] + r2 * (q[k2] + r2 * q[k3]));
  *xd = x * radial + T(2) * q[p1] * x * y + q[p2] * (r2 + T(2) * x * x);
  *yd = y * radial + q[p1] * (r2 + T(2) * y * y) + T(2) * q[p2] * x * y;
}

// Camera-frame point -> pixel. Returns false (uv untouched) for points not in front of the camera.
template <typename T>
bool project(const T* q, const T* p_camera, T* uv) {
  if (!(p_camera[2] > T(0))) return false;
  const T x = p_camera[0] / p_camera[2];
  const T y = p_camera[1] / p_camera[2];
  T xd, yd;
  distort(q, x, y, &xd, &yd);
  uv[0] = q[cx] + q[fx] * xd;
  uv[1] = q[cy] + q[fy] * yd;
  return true;
}

// Pixel -> normalized undistorted (x, y) by 30 fixed-point steps x = (x_d - tangential) / radial,
// as OpenCV's undistortPoints does (it converges for the distortions of real lenses).
inline void undistort(const Params& q, double u, double v, double* x_out, double* y_out) {
  const double xd = (u - q[cx]) / q[fx], yd = (v - q[cy]) / q[fy];
  double x = xd, y = yd;
  for (int iteration = 0; iteration < 30; ++iteration) {
    const double r2 = x * x + y * y;
    const double radial = 1 + r2 * (q[k1] + r2 * (q[k2] + r2 * q[k3]));
    const double dx = 2 * q[p1] * x * y + q[p2] * (r2 + 2 * x * x);
    const double dy = q[p1] * (r2 + 2 * y * y) + 2 * q[p2] * x * y;
    x = (xd - dx) / radial;
    y = (yd - dy) / radial;
  }
  *x_out = x;
  *y_out = y;
}

// Pixel -> unit ray in the camera frame; false when the fixed point does not reproduce the pixel
// to 1e-9 of a focal length.
inline bool unproject(const Params& q, double u, double v, Eigen::Vector3d* ray) {
  double x, y, xd, yd;
  undistort(q, u, v, &x, &y);
  distort(q.data(), x, y, &xd, &yd);
  if (!(std::hypot(xd - (u - q[cx]) / q[fx], yd - (v - q[cy]) / q[fy]) < 1e-9)) return false;
  *ray = Eigen::Vector3d(x, y, 1.0).normalized();
  return true;
}

// goniocal's model -> OpenCV's: the same camera when b1 = b2 = 0 (OpenCV cannot hold them; the
// exports fit what they can instead). Works on standard deviations as well (a permutation).
inline Params from_goniocal(const Intrinsics& in) {
  return {in[model::ax], in[model::ay], in[model::u0], in[model::v0], in[model::k1],
          in[model::k2], in[model::p2], in[model::p1], in[model::k3]};
}

// OpenCV's model -> goniocal's, b1 = b2 = 0.
inline Intrinsics to_goniocal(const Params& q) {
  Intrinsics in{};
  in[model::ax] = q[fx], in[model::ay] = q[fy], in[model::u0] = q[cx], in[model::v0] = q[cy];
  in[model::k1] = q[k1], in[model::k2] = q[k2], in[model::k3] = q[k3];
  in[model::p1] = q[p2], in[model::p2] = q[p1];
  return in;
}

inline Distortion distortion_coefficients(const Params& q) { return {q[k1], q[k2], q[p1], q[p2], q[k3]}; }

inline Params from_matrix_and_distortion(double fx_, double fy_, double cx_, double cy_, const Distortion& d) {
  return {fx_, fy_, cx_, cy_, d[0], d[1], d[2], d[3], d[4]};
}

}  // namespace goniocal::model::opencv
