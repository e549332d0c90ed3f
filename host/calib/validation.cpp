#include "calib/validation.h"

#include <Eigen/LU>
#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>

#include "io/error.h"

namespace goniocal::calib {
namespace {

using model::kRadToArcsec;

// Index of each angle among the sorted distinct values (to 1e-6 degree) of that axis.
std::vector<int> grid_indices(const std::vector<double>& angles) {
  std::vector<long long> keys;
  for (double a : angles) keys.push_back(std::llround(a * 1e6));
  std::vector<long long> distinct = keys;
  std::sort(distinct.begin(), distinct.end());
  distinct.erase(std::unique(distinct.begin(), distinct.end()), distinct.end());
  std::vector<int> out;
  for (long long k : keys)
    out.push_back(static_cast<int>(std::lower_bound(distinct.begin(), distinct.end(), k) - distinct.begin()));
  return out;
}

double per_coordinate_rms(const CalibrationResult& r) { return std::sqrt((r.rms_u_px * r.rms_u_px + r.rms_v_px * r.rms_v_px) / 2); }

struct HeldOut {
  size_t n = 0;
  double rms_px = 0, rms_arcsec = 0;  // per coordinate
};

// Residuals of `held` under a fit that did not see it. With --robust the held-out positions get
// the same k-sigma test the fit applied to its own.
HeldOut predict_held_out(const CalibrationResult& fit, const ObservationSet& held, const SolveOptions& options) {
  double sum_px = 0, sum_angle = 0;
  HeldOut out;
  const double sigma = per_coordinate_rms(fit);
  for (const auto& o : held.observations) {
    double uv[2];
    if (!predict_observation(fit, o, uv)) continue;
    const double du = uv[0] - o.u, dv = uv[1] - o.v;
    if (options.robust && std::hypot(du, dv) > options.reject_k_sigma * sigma) continue;
    sum_px += du * du + dv * dv;
    sum_angle += std::pow(du / fit.intrinsics[model::ax], 2) + std::pow(dv / fit.intrinsics[model::ay], 2);
    ++out.n;
  }
  if (out.n == 0) throw Error(ErrorKind::solve_failed, held.source + ": no observation could be predicted");
  out.rms_px = std::sqrt(sum_px / (2.0 * static_cast<double>(out.n)));
  out.rms_arcsec = std::sqrt(sum_angle / (2.0 * static_cast<double>(out.n))) * kRadToArcsec;
  return out;
}

}  // namespace

CrossValidation cross_validate(const ObservationSet& set, const CameraSpec& camera, const SolveOptions& options) {
  std::vector<double> psis, phis;
  for (const auto& o : set.observations) psis.push_back(o.psi_deg), phis.push_back(o.phi_deg);
  const auto psi_index = grid_indices(psis), phi_index = grid_indices(phis);
  const char* names[4] = {"psi even, phi even", "psi even, phi odd", "psi odd, phi even", "psi odd, phi odd"};
  std::vector<ObservationSet> groups(4), others(4);
  for (size_t i = 0; i < set.observations.size(); ++i) {
    const int g = 2 * (psi_index[i] % 2) + (phi_index[i] % 2);
    for (int k = 0; k < 4; ++k) (k == g ? groups : others)[static_cast<size_t>(k)].observations.push_back(set.observations[i]);
  }
  SolveOptions fast = options;
  fast.compute_covariance = false;
  CrossValidation cv;
  for (size_t k = 0; k < 4; ++k) {
    groups[k].source = set.source + " (" + names[k] + ")";
    others[k].source = set.source + " (all but " + names[k] + ")";
    CrossValidationGroup group;
    group.name = names[k];
    group.n_observations = groups[k].observations.size();
    const CalibrationResult own = solve_rotary(groups[k], camera, fast);
    group.intrinsics = own.intrinsics;
    group.rms_px = per_coordinate_rms(own);
    const CalibrationResult rest = solve_rotary(others[k], camera, fast);
    const HeldOut held = predict_held_out(rest, groups[k], options);
    group.heldout_rms_px = held.rms_px;
    group.heldout_rms_arcsec = held.rms_arcsec;
    cv.groups.push_back(group);
  }
  double largest_psi = 0, largest_phi = 0;
  for (const auto& o : set.observations)
    largest_psi = std::max(largest_psi, std::abs(o.psi_deg)), largest_phi = std::max(largest_phi, std::abs(o.phi_deg));
  ObservationSet inner{set.source + " (inner 2/3)", {}}, ring{set.source + " (outer ring)", {}};
  for (const auto& o : set.observations) {
    const bool inside = std::abs(o.psi_deg) <= largest_psi * 2 / 3 + 1e-9 && std::abs(o.phi_deg) <= largest_phi * 2 / 3 + 1e-9;
    (inside ? inner : ring).observations.push_back(o);
  }
  if (!ring.observations.empty()) {
    const HeldOut held = predict_held_out(solve_rotary(inner, camera, fast), ring, options);
    cv.outer_ring_n = held.n;
    cv.outer_ring_rms_px = held.rms_px;
    cv.outer_ring_rms_arcsec = held.rms_arcsec;
  }
  for (size_t p = 0; p < static_cast<size_t>(model::kIntrinsicCount); ++p) {
    double mean = 0, var = 0;
    for (const auto& g : cv.groups) mean += g.intrinsics[p] / 4.0;
    for (const auto& g : cv.groups) var += (g.intrinsics[p] - mean) * (g.intrinsics[p] - mean) / 3.0;
    cv.mean[p] = mean;
    cv.std_dev[p] = std::sqrt(var);
  }
  return cv;
}

std::vector<PointFit> per_point_paper_fits(const ObservationSet& set, const CameraSpec& camera,
                                           const SolveOptions& options) {
  std::vector<PointFit> fits;
  if (options.distances.size() < 2) return fits;
  SolveOptions paper = options;
  paper.model = ModelKind::paper;
  paper.distances.clear();
  for (const auto& prior : options.distances) {
    ObservationSet one;
    one.source = set.source + " (point " + prior.point + ")";
    for (const auto& o : set.observations)
      if (o.point == prior.point) one.observations.push_back(o);
    if (one.observations.empty()) continue;
    const CalibrationResult r = solve_rotary(one, camera, paper);
    fits.push_back(PointFit{prior.point, prior.metres, r.intrinsics, r.std});
  }
  return fits;
}

ProjectionComparison compare_by_projection(const CalibrationResult& a, const CalibrationResult& b) {
  const PixelBox field = calibrated_field(a);
  std::vector<Eigen::Vector2d> pixels;
  std::vector<Eigen::Vector3d> rays_a, rays_b;
  const int n = 41;
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) {
      const Eigen::Vector2d p(field.u_min + (field.u_max - field.u_min) * i / (n - 1.0),
                              field.v_min + (field.v_max - field.v_min) * j / (n - 1.0));
      Eigen::Vector3d ra, rb;
      if (!model::unproject(a.intrinsics, p.x(), p.y(), &ra) || !model::unproject(b.intrinsics, p.x(), p.y(), &rb)) continue;
      pixels.push_back(p), rays_a.push_back(ra), rays_b.push_back(rb);
    }
  if (pixels.size() < 10) throw Error(ErrorKind::solve_failed, "compare: the models cannot be inverted over the field");
  // Kabsch: the rotation Q minimising sum |Q ra - rb|^2.
  Eigen::Matrix3d h = Eigen::Matrix3d::Zero();
  for (size_t k = 0; k < pixels.size(); ++k) h += rays_a[k] * rays_b[k].transpose();
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(h, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d d = Eigen::Matrix3d::Identity();
  d(2, 2) = (svd.matrixV() * svd.matrixU().transpose()).determinant() < 0 ? -1 : 1;
  ProjectionComparison out;
  out.rotation = svd.matrixV() * d * svd.matrixU().transpose();
  out.rotation_arcsec = std::acos(std::clamp((out.rotation.trace() - 1) / 2, -1.0, 1.0)) * kRadToArcsec;
  double sum = 0;
  for (size_t k = 0; k < pixels.size(); ++k) {
    const Eigen::Vector3d r = out.rotation * rays_a[k];
    double uv[2];
    if (!model::project(b.intrinsics.data(), r.data(), uv)) continue;
    const double e = std::hypot(uv[0] - pixels[k].x(), uv[1] - pixels[k].y());
    sum += e * e;
    out.max_px = std::max(out.max_px, e);
    ++out.n_samples;
  }
  out.rms_px = std::sqrt(sum / static_cast<double>(std::max<size_t>(out.n_samples, 1)));
  return out;
}

std::vector<std::string> calibration_failures(const CalibrationResult& r) {
  std::vector<std::string> out;
  char text[400];
  if (!(std::max(r.rms_u_px, r.rms_v_px) <= kFailedResidualRmsPx)) {
    std::snprintf(text, sizeof text,
                  "residual RMS %.3g / %.3g px (u / v) is above %.3g px, far more than any centroid or corner noise",
                  r.rms_u_px, r.rms_v_px, kFailedResidualRmsPx);
    out.emplace_back(text);
  }
  const auto& in = r.intrinsics;
  if (r.camera.width > 0 && r.camera.height > 0 &&
      !(in[model::u0] >= -0.5 && in[model::u0] <= r.camera.width - 0.5 && in[model::v0] >= -0.5 &&
        in[model::v0] <= r.camera.height - 0.5)) {
    std::snprintf(text, sizeof text, "the principal point (%.6g, %.6g) px lies outside the %dx%d image", in[model::u0],
                  in[model::v0], r.camera.width, r.camera.height);
    out.emplace_back(text);
  }
  if (r.camera.pixel_pitch_um > 0 && r.camera.focal_mm > 0) {
    const double nominal = r.camera.focal_mm * 1000.0 / r.camera.pixel_pitch_um;
    for (const int p : {model::ax, model::ay}) {
      const double value = in[static_cast<size_t>(p)];
      if (!(std::abs(value / nominal - 1) <= kFailedFocalDeviation)) {
        std::snprintf(text, sizeof text,
                      "%s = %.6g px is %.0f %% away from the %.6g px that a %.4g mm lens on %.4g um pixels gives (more "
                      "than %.0f %%)",
                      std::string(model::kIntrinsicNames[static_cast<size_t>(p)]).c_str(), value,
                      100 * std::abs(value / nominal - 1), nominal, r.camera.focal_mm, r.camera.pixel_pitch_um,
                      100 * kFailedFocalDeviation);
        out.emplace_back(text);
        break;
      }
    }
  }
  if (!r.solver.converged) out.emplace_back("the solver stopped without converging");
  return out;
}

CalibrationResult rescaled(const CalibrationResult& r, int width, int height) {
  if (r.camera.width <= 0 || r.camera.height <= 0 || width <= 0 || height <= 0)
    throw Error(ErrorKind::bad_input, "cannot rescale a calibration whose image size is not known");
  const double sx = static_cast<double>(width) / r.camera.width, sy = static_cast<double>(height) / r.camera.height;
  CalibrationResult out = r;
  out.camera.width = width, out.camera.height = height;
  out.camera.pixel_pitch_um = r.camera.pixel_pitch_um / sx;
  auto scale_parameters = [&](model::Intrinsics& in, bool offsets) {
    in[model::ax] *= sx, in[model::ay] *= sy;
    in[model::u0] = offsets ? (in[model::u0] + 0.5) * sx - 0.5 : in[model::u0] * sx;
    in[model::v0] = offsets ? (in[model::v0] + 0.5) * sy - 0.5 : in[model::v0] * sy;
  };
  scale_parameters(out.intrinsics, true);
  scale_parameters(out.std, false);
  for (auto& o : out.residuals) {
    o.u = (o.u + 0.5) * sx - 0.5, o.v = (o.v + 0.5) * sy - 0.5;
    o.du *= sx, o.dv *= sy;
  }
  out.rms_u_px *= sx, out.rms_v_px *= sy;
  out.warnings.push_back("rescaled from " + std::to_string(r.camera.width) + "x" + std::to_string(r.camera.height) +
                         " to " + std::to_string(width) + "x" + std::to_string(height));
  return out;
}

}  // namespace goniocal::calib
