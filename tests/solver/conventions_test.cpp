// Pins the conventions of docs/conventions.md: if one of these fails, the documentation, the
// simulator and every stored RESULT.json disagree with the code.
#include <gtest/gtest.h>

#include <cmath>

#include "model/camera_model.h"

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

}  // namespace
}  // namespace goniocal::model
