// Both camera models of host/model through one typed suite (goniocal's, camera_model.h, and
// OpenCV's, opencv_model.h): project then unproject over the whole image, Jets against central
// differences, points behind the camera refused, the principal point on the axis; then the
// conversions between the two and OpenCV's own cv::projectPoints as the reference.
#include <ceres/jet.h>
#include <gtest/gtest.h>

#include <opencv2/calib3d.hpp>

#include "model/camera_model.h"
#include "model/opencv_model.h"

namespace goniocal::model {
namespace {

// What the typed suite needs of a model, and a realistic camera of it (2048x2048, 25 mm at 5.5 um,
// the published experiment's distortion).
struct Goniocal {
  using Params = Intrinsics;
  static constexpr int kCount = kIntrinsicCount;
  static constexpr auto kNames = kIntrinsicNames;
  static Params realistic() { return {4562.11, 4562.96, 988.90, 1024.51, -0.3145, -0.0019, 0.9129, 3.59e-5, 2.0e-4, 0.0, 4.42e-5}; }
  static Eigen::Vector2d centre(const Params& q) { return {q[u0], q[v0]}; }
  template <typename T>
  static bool project(const T* q, const T* p, T* uv) { return model::project(q, p, uv); }
  static bool unproject(const Params& q, double u, double v, Eigen::Vector3d* ray) { return model::unproject(q, u, v, ray); }
};

struct OpenCv {
  using Params = opencv::Params;
  static constexpr int kCount = opencv::kParamCount;
  static constexpr auto kNames = opencv::kParamNames;
  static Params realistic() { return {4562.11, 4562.96, 988.90, 1024.51, -0.3145, -0.0019, 2.0e-4, 3.59e-5, 0.9129}; }
  static Eigen::Vector2d centre(const Params& q) { return {q[opencv::cx], q[opencv::cy]}; }
  template <typename T>
  static bool project(const T* q, const T* p, T* uv) { return opencv::project(q, p, uv); }
  static bool unproject(const Params& q, double u, double v, Eigen::Vector3d* ray) { return opencv::unproject(q, u, v, ray); }
};

template <typename Model>
class CameraModel : public ::testing::Test {};
using Models = ::testing::Types<Goniocal, OpenCv>;
class ModelNames {
 public:
  template <typename T>
  static std::string GetName(int) {
    return std::is_same_v<T, Goniocal> ? "Goniocal" : "OpenCv";
  }
};
TYPED_TEST_SUITE(CameraModel, Models, ModelNames);

TYPED_TEST(CameraModel, UnprojectInvertsProjectOverTheWholeImage) {
  const auto q = TypeParam::realistic();
  for (int i = 0; i <= 20; ++i) {
    for (int j = 0; j <= 20; ++j) {
      const double u = 2047.0 * i / 20, v = 2047.0 * j / 20;
      Eigen::Vector3d ray;
      ASSERT_TRUE(TypeParam::unproject(q, u, v, &ray)) << u << "," << v;
      EXPECT_NEAR(ray.norm(), 1, 1e-12);
      double uv[2];
      ASSERT_TRUE(TypeParam::project(q.data(), ray.data(), uv));
      EXPECT_NEAR(uv[0], u, 1e-8);
      EXPECT_NEAR(uv[1], v, 1e-8);
    }
  }
}

TYPED_TEST(CameraModel, RefusesPointsBehindTheCamera) {
  const auto q = TypeParam::realistic();
  const double behind[3] = {0.1, 0.1, -1}, in_plane[3] = {1, 0, 0};
  double uv[2] = {-7, -7};
  EXPECT_FALSE(TypeParam::project(q.data(), behind, uv));
  EXPECT_FALSE(TypeParam::project(q.data(), in_plane, uv));
  EXPECT_EQ(uv[0], -7);
}

TYPED_TEST(CameraModel, TheOpticalAxisMeetsThePrincipalPointAtAnyDistance) {
  const auto q = TypeParam::realistic();
  for (double z : {0.01, 1.0, 1e4}) {
    const double p[3] = {0, 0, z};
    double uv[2];
    ASSERT_TRUE(TypeParam::project(q.data(), p, uv));
    EXPECT_EQ(Eigen::Vector2d(uv[0], uv[1]), TypeParam::centre(q));
  }
}

TYPED_TEST(CameraModel, JetDerivativesMatchCentralDifferences) {
  constexpr int n = TypeParam::kCount;
  using Jet = ceres::Jet<double, n + 3>;
  const auto q = TypeParam::realistic();
  // Derivatives by every parameter and by the point, at points across the field.
  for (const Eigen::Vector3d& point : {Eigen::Vector3d(0.15, -0.12, 1.0), Eigen::Vector3d(-0.2, 0.21, 1.3),
                                      Eigen::Vector3d(0.01, 0.0, 0.5)}) {
    Jet jets[n], p[3];
    for (int k = 0; k < n; ++k) jets[k] = Jet(q[static_cast<size_t>(k)], k);
    for (int c = 0; c < 3; ++c) p[c] = Jet(point[c], n + c);
    Jet uv[2];
    ASSERT_TRUE(TypeParam::project(jets, p, uv));
    for (int k = 0; k < n + 3; ++k) {
      auto plus = q, minus = q;
      Eigen::Vector3d pp = point, pm = point;
      const double h = 1e-6 * std::max(1.0, std::abs(k < n ? q[static_cast<size_t>(k)] : point[k - n]));
      if (k < n) plus[static_cast<size_t>(k)] += h, minus[static_cast<size_t>(k)] -= h;
      else pp[k - n] += h, pm[k - n] -= h;
      double up[2], um[2];
      ASSERT_TRUE(TypeParam::project(plus.data(), pp.data(), up));
      ASSERT_TRUE(TypeParam::project(minus.data(), pm.data(), um));
      for (int c = 0; c < 2; ++c) {
        const double numeric = (up[c] - um[c]) / (2 * h);
        EXPECT_NEAR(uv[c].v[k], numeric, 1e-5 * std::max(1.0, std::abs(numeric)))
            << (k < n ? std::string(TypeParam::kNames[static_cast<size_t>(k)]) : "point " + std::to_string(k - n));
      }
    }
  }
}

TYPED_TEST(CameraModel, ProjectsABatchOfPointsAsOneByOne) {
  // The same function serves the solvers (one residual at a time) and a batch over a grid.
  const auto q = TypeParam::realistic();
  std::vector<Eigen::Vector3d> points;
  for (int i = -5; i <= 5; ++i)
    for (int j = -5; j <= 5; ++j) points.emplace_back(0.04 * i, 0.04 * j, 1.0 + 0.01 * (i + j));
  std::vector<Eigen::Vector2d> batch(points.size());
  for (size_t k = 0; k < points.size(); ++k) ASSERT_TRUE(TypeParam::project(q.data(), points[k].data(), batch[k].data()));
  for (size_t k = 0; k < points.size(); k += 17) {
    double uv[2];
    ASSERT_TRUE(TypeParam::project(q.data(), points[k].data(), uv));
    EXPECT_EQ(batch[k], Eigen::Vector2d(uv[0], uv[1]));
  }
  // Distortion moves points outward or inward smoothly: neighbours stay neighbours.
  for (size_t k = 1; k < batch.size(); ++k) {
    if (k % 11 == 0) continue;  // the next row starts
    EXPECT_LT((batch[k] - batch[k - 1]).norm(), 400) << k;
  }
}

TEST(OpenCvModel, AgreesWithOpenCvsOwnProjectPoints) {
  const opencv::Params q = OpenCv::realistic();
  const opencv::Distortion d = opencv::distortion_coefficients(q);
  const cv::Matx33d k(q[opencv::fx], 0, q[opencv::cx], 0, q[opencv::fy], q[opencv::cy], 0, 0, 1);
  std::vector<cv::Point3d> points;
  for (int i = -4; i <= 4; ++i)
    for (int j = -4; j <= 4; ++j) points.emplace_back(0.05 * i, 0.05 * j, 1.0);
  std::vector<cv::Point2d> theirs;
  cv::projectPoints(points, cv::Vec3d(0, 0, 0), cv::Vec3d(0, 0, 0), k, std::vector<double>(d.begin(), d.end()), theirs);
  for (size_t n = 0; n < points.size(); ++n) {
    double uv[2];
    ASSERT_TRUE(opencv::project(q.data(), &points[n].x, uv));
    EXPECT_NEAR(uv[0], theirs[n].x, 1e-9);
    EXPECT_NEAR(uv[1], theirs[n].y, 1e-9);
  }
}

TEST(OpenCvModel, ConvertsToAndFromGoniocalsModelWithP1AndP2Swapped) {
  const opencv::Params q = OpenCv::realistic();
  const Intrinsics in = opencv::to_goniocal(q);
  EXPECT_EQ(in[p1], q[opencv::p2]);
  EXPECT_EQ(in[p2], q[opencv::p1]);
  EXPECT_EQ(in[b1], 0.0);
  EXPECT_EQ(in[b2], 0.0);
  EXPECT_EQ(opencv::from_goniocal(in), q);
  // From goniocal's side everything but b1 and b2 survives the round trip.
  Intrinsics g = Goniocal::realistic();
  const Intrinsics back = opencv::to_goniocal(opencv::from_goniocal(g));
  g[b1] = g[b2] = 0;
  EXPECT_EQ(back, g);
  // The same camera: both models put every point on the same pixel.
  for (const Eigen::Vector3d& p : {Eigen::Vector3d(0.2, -0.1, 1), Eigen::Vector3d(-0.23, 0.2, 1.5)}) {
    double a[2], b[2];
    ASSERT_TRUE(project(in.data(), p.data(), a));
    ASSERT_TRUE(opencv::project(q.data(), p.data(), b));
    EXPECT_NEAR(a[0], b[0], 1e-9);
    EXPECT_NEAR(a[1], b[1], 1e-9);
  }
  // distCoeffs order k1 k2 p1 p2 k3.
  const opencv::Distortion d = opencv::distortion_coefficients(q);
  EXPECT_EQ(d, (opencv::Distortion{q[opencv::k1], q[opencv::k2], q[opencv::p1], q[opencv::p2], q[opencv::k3]}));
  EXPECT_EQ(opencv::from_matrix_and_distortion(q[opencv::fx], q[opencv::fy], q[opencv::cx], q[opencv::cy], d), q);
}

}  // namespace
}  // namespace goniocal::model
