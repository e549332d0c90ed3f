// The table-to-camera chain p_C = R_RC R_i p_R0 + t_RC (docs/conventions.md), one function for the
// solver (quaternion R_RC, Jets), the simulator and the emulator (matrices), and the rotations the
// simulations state in degrees.
#include <ceres/jet.h>
#include <gtest/gtest.h>

#include "model/camera_model.h"

namespace goniocal::model {
namespace {

TEST(TableToCamera, IsRrcTimesRiTimesThePointPlusTheCentre) {
  const Eigen::Matrix3d r_rc = rotation_xyz_deg({0.2, -0.3, 0.1});
  const Eigen::Vector3d p_r0(0.01, -0.02, 3.75), t_rc(0.0008, -0.0005, 0.005);
  const double psi = 7 * kDegToRad, phi = -11 * kDegToRad;
  const Eigen::Vector3d expected = r_rc * (table_rotation(psi, phi) * p_r0) + t_rc;
  EXPECT_EQ(table_to_camera(r_rc, psi, phi, p_r0, t_rc), expected);
  EXPECT_EQ(table_to_camera(r_rc, psi, phi, p_r0), expected - t_rc);
  // The solver's quaternion form agrees with the matrix form.
  const Eigen::Quaterniond q(r_rc);
  EXPECT_LT((table_to_camera(q, psi, phi, p_r0, t_rc) - expected).norm(), 1e-14);
  // At the table's zero only R_RC and t_RC act.
  EXPECT_LT((table_to_camera(r_rc, 0.0, 0.0, p_r0, t_rc) - (r_rc * p_r0 + t_rc)).norm(), 1e-15);
}

TEST(TableToCamera, CarriesJetsThroughTheAnglesAndTheRotation) {
  using Jet = ceres::Jet<double, 2>;
  const Eigen::Quaternion<Jet> q(Jet(1), Jet(0), Jet(0), Jet(0));
  const Eigen::Matrix<Jet, 3, 1> p(Jet(0), Jet(0), Jet(1));
  const Eigen::Matrix<Jet, 3, 1> c = table_to_camera<Jet>(q, Jet(0.0, 0), Jet(0.0, 1), p);
  // d/dpsi of Rx(psi) (0,0,1) at 0 is (0, 1, 0); d/dphi of Ry(phi) (0,0,1) is (-1, 0, 0).
  EXPECT_DOUBLE_EQ(c.y().v[0], 1.0);
  EXPECT_DOUBLE_EQ(c.x().v[1], -1.0);
}

TEST(RotationXyzDeg, IsRzRyRxOfTheAnglesInDegrees) {
  const Eigen::Matrix3d r = rotation_xyz_deg({90, 0, 0});
  EXPECT_LT((r * Eigen::Vector3d::UnitY() - Eigen::Vector3d::UnitZ()).norm(), 1e-15);
  const Eigen::Matrix3d z = rotation_xyz_deg({0, 0, 90});
  EXPECT_LT((z * Eigen::Vector3d::UnitX() - Eigen::Vector3d::UnitY()).norm(), 1e-15);
  // Order: x first, then y, then z.
  const Eigen::Vector3d a(10, -20, 30);
  const Eigen::Matrix3d expected = rotation_xyz_deg({0, 0, a.z()}) * rotation_xyz_deg({0, a.y(), 0}) * rotation_xyz_deg({a.x(), 0, 0});
  EXPECT_LT((rotation_xyz_deg(a) - expected).norm(), 1e-15);
  EXPECT_DOUBLE_EQ(kRadToArcsec, kRadToDeg * kArcsecPerDeg);
  EXPECT_DOUBLE_EQ(kDegToRad * kRadToDeg, 1.0);
}

}  // namespace
}  // namespace goniocal::model
