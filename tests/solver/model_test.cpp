// The camera model: project/unproject agree, Jets give the derivative numeric differences give,
// points behind the camera are refused.
#include <ceres/jet.h>
#include <gtest/gtest.h>

#include "calib/simulate.h"
#include "model/camera_model.h"

namespace goniocal::model {
namespace {

TEST(CameraModel, UnprojectInvertsProjectOverTheWholeImage) {
  const Intrinsics in = calib::published_intrinsics();
  for (int i = 0; i <= 20; ++i) {
    for (int j = 0; j <= 20; ++j) {
      const double u = 2047.0 * i / 20, v = 2047.0 * j / 20;
      Eigen::Vector3d ray;
      ASSERT_TRUE(unproject(in, u, v, &ray)) << u << "," << v;
      EXPECT_NEAR(ray.norm(), 1, 1e-12);
      double uv[2];
      ASSERT_TRUE(project(in.data(), ray.data(), uv));
      EXPECT_NEAR(uv[0], u, 1e-8);
      EXPECT_NEAR(uv[1], v, 1e-8);
    }
  }
}

TEST(CameraModel, RefusesPointsBehindTheCamera) {
  const Intrinsics in = calib::published_intrinsics();
  const double behind[3] = {0.1, 0.1, -1}, in_plane[3] = {1, 0, 0};
  double uv[2] = {-7, -7};
  EXPECT_FALSE(project(in.data(), behind, uv));
  EXPECT_FALSE(project(in.data(), in_plane, uv));
  EXPECT_EQ(uv[0], -7);
}

TEST(CameraModel, JetDerivativesMatchCentralDifferences) {
  using Jet = ceres::Jet<double, kIntrinsicCount>;
  const Intrinsics in = calib::published_intrinsics();
  Jet jets[kIntrinsicCount];
  for (int k = 0; k < kIntrinsicCount; ++k) jets[k] = Jet(in[static_cast<size_t>(k)], k);
  const Jet point[3] = {Jet(0.15), Jet(-0.12), Jet(1.0)};
  Jet uv[2];
  ASSERT_TRUE(project(jets, point, uv));
  for (int k = 0; k < kIntrinsicCount; ++k) {
    const double h = 1e-6 * std::max(1.0, std::abs(in[static_cast<size_t>(k)]));
    Intrinsics plus = in, minus = in;
    plus[static_cast<size_t>(k)] += h;
    minus[static_cast<size_t>(k)] -= h;
    const double p[3] = {0.15, -0.12, 1.0};
    double up[2], um[2];
    ASSERT_TRUE(project(plus.data(), p, up));
    ASSERT_TRUE(project(minus.data(), p, um));
    for (int c = 0; c < 2; ++c) {
      const double numeric = (up[c] - um[c]) / (2 * h);
      EXPECT_NEAR(uv[c].v[k], numeric, 1e-5 * std::max(1.0, std::abs(numeric))) << kIntrinsicNames[static_cast<size_t>(k)];
    }
  }
}

}  // namespace
}  // namespace goniocal::model
