#include "calib/simulate.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <random>

#include "io/error.h"

namespace goniocal::calib {

model::Intrinsics published_intrinsics() {
  return {4562.11, 4562.96, 988.90, 1024.51, -0.3145, -0.0019, 0.9129, 3.59e-5, 2.0e-4, 0.0, 4.42e-5};
}

CameraSpec published_camera() { return CameraSpec{2048, 2048, 5.5, 25.0}; }

size_t AngleGrid::count() const {
  if (!std::isfinite(min_deg) || !std::isfinite(max_deg) || !std::isfinite(step_deg) || !(step_deg > 0) ||
      max_deg < min_deg)
    throw Error(ErrorKind::usage, "angle grid: need finite numbers, step > 0 and max >= min");
  const double n = std::floor((max_deg - min_deg) / step_deg + 1e-9);
  if (n >= 1e9) throw Error(ErrorKind::usage, "angle grid: more than a billion angles per axis");
  return static_cast<size_t>(n) + 1;
}

std::vector<double> AngleGrid::values() const {
  const size_t n = count();
  std::vector<double> out;
  out.reserve(n);
  for (size_t i = 0; i < n; ++i) out.push_back(min_deg + step_deg * static_cast<double>(i));
  return out;
}

std::vector<SimulatedPoint> points_at_distances(const std::vector<double>& distances_m) {
  std::vector<SimulatedPoint> points;
  const double n = static_cast<double>(distances_m.size());
  for (size_t k = 0; k < distances_m.size(); ++k) {
    SimulatedPoint p;
    p.id = "P" + std::to_string(k + 1);
    p.distance_m = distances_m[k];
    const double offset = 0.02 * (static_cast<double>(k) - (n - 1) / 2.0);
    p.direction = Eigen::Vector3d(0.002 + offset, -0.001 - 0.5 * offset, 1).normalized();
    points.push_back(p);
  }
  return points;
}

Eigen::Matrix3d rolled_mount(const Eigen::Matrix3d& r_rc, double roll_deg) {
  return Eigen::AngleAxisd(roll_deg * model::kDegToRad, Eigen::Vector3d::UnitZ()).toRotationMatrix().transpose() * r_rc;
}

Simulation simulate(const SimulationConfig& c) {
  using model::kArcsecPerDeg;
  using model::kDegToRad;
  Simulation sim;
  std::mt19937_64 rng(c.seed);
  std::normal_distribution<double> gauss(0.0, 1.0);
  const Eigen::Matrix3d r_rc = model::rotation_xyz_deg(c.rotation_deg);
  const auto psis = c.psi.values(), phis = c.phi.values();
  if (c.mount_roll_deg.empty()) throw Error(ErrorKind::usage, "simulate: at least one mount");
  const size_t total = c.mount_roll_deg.size() * c.points.size() * psis.size() * phis.size();
  size_t done = 0;
  for (size_t mount = 0; mount < c.mount_roll_deg.size(); ++mount) {
    const Eigen::Matrix3d r_mount = rolled_mount(r_rc, c.mount_roll_deg[mount]);
    const Eigen::Vector3d t_m = rolled_mount(Eigen::Matrix3d::Identity(), c.mount_roll_deg[mount]) * c.t_rc_mm / 1000.0;
    for (const auto& point : c.points) {
      const Eigen::Vector3d p_r0 = point.direction.normalized() * point.distance_m;
      for (double psi : psis) {
        if (c.progress) c.progress(done, total);  // before the row: a long first row shows too
        done += phis.size();
        for (double phi : phis) {
          const Eigen::Vector3d p_c = r_mount * model::table_point(c.table, psi * kDegToRad, phi * kDegToRad, p_r0) + t_m;
          double uv[2];
          if (!model::project(c.intrinsics.data(), p_c.data(), uv)) continue;
          Observation o;
          o.mount = static_cast<int>(mount);
          o.point = point.id;
          o.psi_deg = psi + c.encoder_noise_arcsec / kArcsecPerDeg * gauss(rng);
          o.phi_deg = phi + c.encoder_noise_arcsec / kArcsecPerDeg * gauss(rng);
          o.u = uv[0] + c.noise_px * gauss(rng);
          o.v = uv[1] + c.noise_px * gauss(rng);
          if (o.u < 0 || o.v < 0 || o.u > c.camera.width - 1.0 || o.v > c.camera.height - 1.0) {
            ++sim.n_outside_image;
            continue;
          }
          o.line = sim.observations.size() + 2;
          sim.observations.push_back(o);
        }
      }
    }
  }
  if (c.progress) c.progress(total, total);
  std::uniform_real_distribution<double> uniform(0.0, 1.0);
  for (int k = 0; k < c.outliers && !sim.observations.empty(); ++k) {
    auto& o = sim.observations[static_cast<size_t>(uniform(rng) * static_cast<double>(sim.observations.size())) %
                               sim.observations.size()];
    const double size = 3 + 7 * uniform(rng), angle = 2 * M_PI * uniform(rng);
    o.u = std::clamp(o.u + size * std::cos(angle), 0.0, c.camera.width - 1.0);
    o.v = std::clamp(o.v + size * std::sin(angle), 0.0, c.camera.height - 1.0);
  }
  CalibrationResult& t = sim.truth;
  t.model = "truth";
  t.camera = c.camera;
  t.intrinsics = c.intrinsics;
  t.std.fill(std::nan(""));
  t.R_rc = rolled_mount(r_rc, c.mount_roll_deg[0]);
  t.t_rc_mm = rolled_mount(Eigen::Matrix3d::Identity(), c.mount_roll_deg[0]) * c.t_rc_mm;
  t.table.errors = c.table;
  t.table.is_truth = true;
  t.n_mounts = static_cast<int>(c.mount_roll_deg.size());
  if (c.mount_roll_deg.size() > 1)
    for (size_t mount = 0; mount < c.mount_roll_deg.size(); ++mount)
      t.mounts.push_back({static_cast<int>(mount), rolled_mount(r_rc, c.mount_roll_deg[mount]),
                          Eigen::Vector3d(rolled_mount(Eigen::Matrix3d::Identity(), c.mount_roll_deg[mount]) * c.t_rc_mm)});
  for (const auto& point : c.points) t.points.push_back({point.id, point.direction.normalized(), point.distance_m, std::nullopt});
  t.rms_u_px = t.rms_v_px = c.noise_px;
  t.n_observations = sim.observations.size();
  if (sim.n_outside_image > 0)
    t.warnings.push_back(std::to_string(sim.n_outside_image) + " simulated spots fell outside the image and were dropped");
  t.source = "simulate seed " + std::to_string(c.seed);
  return sim;
}

}  // namespace goniocal::calib
