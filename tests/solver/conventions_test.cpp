// Pins the conventions of docs/conventions.md: if one of these fails, the documentation, the
// simulator and every stored RESULT.json disagree with the code.
#include <gtest/gtest.h>

#include <cmath>

#include "model/camera_model.h"
#include "model/table_model.h"

namespace goniocal::model {
namespace {

constexpr double kDeg = M_PI / 180.0;

TEST(Conventions, ParameterOrderIsStatedOnce) {
  const char* expected[] = {"ax", "ay", "u0", "v0", "k1", "k2", "k3", "p1", "p2", "b1", "b2"};
  for (int i = 0; i < kIntrinsicCount; ++i) {
    EXPECT_EQ(kIntrinsicNames[static_cast<size_t>(i)], expected[i]);
    EXPECT_EQ(intrinsic_index(expected[i]), i);
  }
  EXPECT_FALSE(intrinsic_index("fx").has_value());
}

TEST(Conventions, TableRotationIsRyOfPhiTimesRxOfPsi) {
  const double psi = 7 * kDeg, phi = -11 * kDeg;
  Eigen::Matrix3d ry, rx;
  ry << std::cos(phi), 0, -std::sin(phi), 0, 1, 0, std::sin(phi), 0, std::cos(phi);
  rx << 1, 0, 0, 0, std::cos(psi), std::sin(psi), 0, -std::sin(psi), std::cos(psi);
  EXPECT_LT((table_rotation(psi, phi) - ry * rx).norm(), 1e-15);
  // Non-commuting order matters: the outer axis is applied first.
  EXPECT_GT((table_rotation(psi, phi) - rx * ry).norm(), 1e-3);
}

TEST(Conventions, PositivePhiMovesTheSpotLeftAndPositivePsiMovesItDown) {
  // A point straight ahead, camera aligned with the table (R_RC = I): a positive inner angle phi
  // moves the spot to smaller u (left), a positive outer angle psi to larger v (down).
  Intrinsics in = nominal_intrinsics(2048, 2048, 5.5, 25);
  const Eigen::Vector3d ahead(0, 0, 1);
  double uv[2];
  const Eigen::Vector3d by_phi = table_rotation(0.0, 5 * kDeg) * ahead;
  ASSERT_TRUE(project(in.data(), by_phi.data(), uv));
  EXPECT_LT(uv[0], in[u0] - 100);
  EXPECT_NEAR(uv[1], in[v0], 1e-9);
  const Eigen::Vector3d by_psi = table_rotation(5 * kDeg, 0.0) * ahead;
  ASSERT_TRUE(project(in.data(), by_psi.data(), uv));
  EXPECT_NEAR(uv[0], in[u0], 1e-9);
  EXPECT_GT(uv[1], in[v0] + 100);
  // Exactly a tan(angle) for an undistorted camera.
  EXPECT_NEAR(uv[1] - in[v0], in[ay] * std::tan(5 * kDeg), 1e-9);
}

TEST(Conventions, PixelCentresAreIntegersSoTheImageCentreIsHalfIntegral) {
  const Intrinsics in = nominal_intrinsics(2048, 1536, 5.5, 25);
  EXPECT_DOUBLE_EQ(in[u0], 1023.5);
  EXPECT_DOUBLE_EQ(in[v0], 767.5);
  EXPECT_DOUBLE_EQ(in[ax], 25.0 / 0.0055);
  const double on_axis[3] = {0, 0, 2};
  double uv[2];
  ASSERT_TRUE(project(in.data(), on_axis, uv));
  EXPECT_DOUBLE_EQ(uv[0], 1023.5);
}

TEST(Conventions, DistortionTermsActAsTheIssueWritesThem) {
  Intrinsics in{};
  in[ax] = in[ay] = 1000;
  const double xn = 0.1, yn = -0.05, r2 = xn * xn + yn * yn;
  const double p[3] = {xn, yn, 1};
  double uv[2];
  for (int term : {k1, k2, k3, p1, p2, b1, b2}) {
    Intrinsics one = in;
    one[static_cast<size_t>(term)] = 1e-2;
    ASSERT_TRUE(project(one.data(), p, uv));
    double dx = 0, dy = 0;
    switch (term) {
      case k1: dx = xn * r2, dy = yn * r2; break;
      case k2: dx = xn * r2 * r2, dy = yn * r2 * r2; break;
      case k3: dx = xn * r2 * r2 * r2, dy = yn * r2 * r2 * r2; break;
      case p1: dx = r2 + 2 * xn * xn, dy = 2 * xn * yn; break;
      case p2: dx = 2 * xn * yn, dy = r2 + 2 * yn * yn; break;
      case b1: dx = xn, dy = 0; break;
      case b2: dx = yn, dy = 0; break;
    }
    EXPECT_NEAR(uv[0], 1000 * (xn + 1e-2 * dx), 1e-10) << kIntrinsicNames[static_cast<size_t>(term)];
    EXPECT_NEAR(uv[1], 1000 * (yn + 1e-2 * dy), 1e-10) << kIntrinsicNames[static_cast<size_t>(term)];
  }
}

TEST(Conventions, NonorthogonalityIsNBetweenRyAndRxAndTiltsThePsiAxisTowardY) {
  const double psi = 7 * kDeg, phi = -11 * kDeg, delta = 0.01;
  Eigen::Matrix3d n;
  n << std::cos(delta), -std::sin(delta), 0, std::sin(delta), std::cos(delta), 0, 0, 0, 1;
  EXPECT_LT((nonorthogonality(delta) - n).norm(), 1e-15);
  EXPECT_LT((table_rotation(psi, phi, delta) - table_rotation(0.0, phi) * n * table_rotation(psi, 0.0)).norm(), 1e-15);
  EXPECT_LT((table_rotation(psi, phi, 0.0) - table_rotation(psi, phi)).norm(), 1e-15);
  // At phi = 0, turning psi rotates about N(delta) x = (cos d, sin d, 0): delta > 0 tilts the
  // outer axis from +x toward +y. R_i = (N Rx N^T) N, and the axis of N Rx N^T is N x.
  const Eigen::Matrix3d about = table_rotation(psi, 0.0, delta) * n.transpose();
  const Eigen::AngleAxisd axis_angle(about);
  // Rx(a) of the conventions turns by a about -x in the right-handed sense, so N Rx(psi) N^T turns
  // by psi about -N x.
  EXPECT_NEAR(axis_angle.angle(), psi, 1e-12);
  const Eigen::Vector3d axis = -axis_angle.axis();
  EXPECT_NEAR(axis.x(), std::cos(delta), 1e-12);
  EXPECT_NEAR(axis.y(), std::sin(delta), 1e-12);
  EXPECT_NEAR(axis.z(), 0, 1e-12);
}

TEST(Conventions, EncoderErrorsMapTheReadingToTheTrueAngleAndBack) {
  EncoderErrors e;
  e.scale = 1e-5;
  e.ecc1_rad = 2 / 206264.8, e.ecc1_phase_rad = 0.3;
  e.ecc2_rad = 1 / 206264.8, e.ecc2_phase_rad = -1.1;
  const double r = 10 * kDeg;
  EXPECT_NEAR(true_angle(e, r), r * (1 + 1e-5) + e.ecc1_rad * std::sin(r + 0.3) + e.ecc2_rad * std::sin(2 * r - 1.1), 1e-16);
  EXPECT_NEAR(encoder_reading(e, true_angle(e, r)), r, 1e-15);
}

TEST(Conventions, TablePointAppliesWobbleAndTheAxisOffset) {
  const Eigen::Vector3d p(0.01, -0.02, 3.0);
  TableErrors t;
  EXPECT_LT((table_point(t, 0.1, -0.2, p) - table_rotation(0.1, -0.2) * p).norm(), 1e-15);
  // The psi axis through (0, 0, o): a point on that axis does not move with psi.
  t.axis_offset_m = 0.002;
  const Eigen::Vector3d on_axis(0.5, 0, 0.002);
  EXPECT_LT((table_point(t, 0.3, 0.0, on_axis) - on_axis).norm(), 1e-15);
  EXPECT_GT((table_point(t, 0.3, 0.0, p) - table_rotation(0.3, 0.0) * p).norm(), 1e-4);
  // Wobble: at phi = -phase the inner axis tilts about +x by w (right-handed), i.e. psi - w.
  TableErrors w;
  w.wobble_rad = 1e-4, w.wobble_phase_rad = 0.4;
  EXPECT_LT((table_point(w, 0.1, -0.4, p) - table_rotation(0.0, -0.4) * table_rotation(0.1 - 1e-4, 0.0) * p).norm(), 1e-12);
}

}  // namespace
}  // namespace goniocal::model
