// The rotary-table solve. Pass structure (each pass a Ceres LM solve from the previous values):
//   1. intrinsics with b1 free (Cauchy loss when robust); if the covariance shows b1 inseparable
//      from ax, hold b1 = 0 and solve again (say so in warnings);
//   2. robust only: reject observations beyond k sigma (MAD scale) and re-solve until stable;
//   3. weight the pixels by 1 / sigma_px (so distance priors balance correctly), solve, and take
//      the covariance scaled by sigma^2 = SSR / (m - n).
#include "calib/rotary_solver.h"

#include <ceres/ceres.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <map>
#include <memory>

#include "calib/uncertainty.h"
#include "io/error.h"

namespace goniocal::calib {
namespace {

using model::kDegToRad;
using model::kRadToArcsec;

// p_C = R_RC R_i (scale * direction) + t_RC, the equation (6), on the solver's parameter
// blocks (R_RC as a quaternion, t_RC absent in the paper model).
template <typename T>
Eigen::Matrix<T, 3, 1> point_in_camera(const T* quaternion_xyzw, const T* direction, const T& scale, const T* t_rc,
                                       double psi_rad, double phi_rad) {
  Eigen::Map<const Eigen::Quaternion<T>> r_rc(quaternion_xyzw);
  const Eigen::Matrix<T, 3, 1> p_r0 = Eigen::Map<const Eigen::Matrix<T, 3, 1>>(direction) * scale;
  if (t_rc == nullptr) return model::table_to_camera<T>(r_rc, T(psi_rad), T(phi_rad), p_r0);
  return model::table_to_camera<T>(r_rc, T(psi_rad), T(phi_rad), p_r0, Eigen::Map<const Eigen::Matrix<T, 3, 1>>(t_rc));
}

// residual = weight * (predicted - observed); false (Ceres retries a smaller step) behind the camera.
template <typename T>
bool weighted_pixel_residual(const T* intr, const Eigen::Matrix<T, 3, 1>& p, double u, double v, double weight,
                             T* residual) {
  T uv[2];
  if (!model::project(intr, p.data(), uv)) return false;
  residual[0] = T(weight) * (uv[0] - T(u));
  residual[1] = T(weight) * (uv[1] - T(v));
  return true;
}

// Published model: intrinsics, R_RC, unit p_R0; residual = weight * (predicted - observed).
struct PaperObservationError {
  double psi, phi, u, v, weight;
  template <typename T>
  bool operator()(const T* intr, const T* q, const T* dir, T* residual) const {
    return weighted_pixel_residual(intr, point_in_camera<T>(q, dir, T(1), nullptr, psi, phi), u, v, weight, residual);
  }
};

// Full model: p_R0 = distance * unit direction, plus t_RC (metres).
struct FullObservationError {
  double psi, phi, u, v, weight;
  template <typename T>
  bool operator()(const T* intr, const T* q, const T* dir, const T* distance, const T* t_rc, T* residual) const {
    return weighted_pixel_residual(intr, point_in_camera<T>(q, dir, distance[0], t_rc, psi, phi), u, v, weight, residual);
  }
};

// A measured distance with its standard deviation.
struct DistancePriorError {
  double metres, sigma;
  template <typename T>
  bool operator()(const T* distance, T* residual) const {
    residual[0] = (distance[0] - T(metres)) / T(sigma);
    return true;
  }
};

struct PointState {
  std::string id;
  std::array<double, 3> direction{0, 0, 1};
  double distance_m = 1;
  std::optional<DistancePrior> prior;
};

struct State {
  model::Intrinsics intrinsics{};
  std::array<double, 4> q_xyzw{0, 0, 0, 1};
  std::array<double, 3> t_rc_m{0, 0, 0};
  std::vector<PointState> points;
  bool hold_b1 = false;
};

struct Built {
  std::unique_ptr<ceres::Problem> problem;
  size_t n_free = 0;
  size_t n_priors = 0;
  size_t n_pixel_residuals = 0;
};

Built build_problem(State& s, const std::vector<Observation>& obs, const std::vector<int>& point_of,
                    const std::vector<bool>& accepted, ModelKind kind, double weight, bool cauchy) {
  Built b;
  b.problem = std::make_unique<ceres::Problem>();
  ceres::Problem& p = *b.problem;
  ceres::LossFunction* loss = cauchy ? new ceres::CauchyLoss(1.0 * weight) : nullptr;
  for (size_t i = 0; i < obs.size(); ++i) {
    if (!accepted[i]) continue;
    const Observation& o = obs[i];
    PointState& point = s.points[static_cast<size_t>(point_of[i])];
    const double psi = o.psi_deg * kDegToRad, phi = o.phi_deg * kDegToRad;
    if (kind == ModelKind::paper) {
      p.AddResidualBlock(new ceres::AutoDiffCostFunction<PaperObservationError, 2, 11, 4, 3>(
                             new PaperObservationError{psi, phi, o.u, o.v, weight}),
                         loss, s.intrinsics.data(), s.q_xyzw.data(), point.direction.data());
    } else {
      p.AddResidualBlock(new ceres::AutoDiffCostFunction<FullObservationError, 2, 11, 4, 3, 1, 3>(
                             new FullObservationError{psi, phi, o.u, o.v, weight}),
                         loss, s.intrinsics.data(), s.q_xyzw.data(), point.direction.data(), &point.distance_m,
                         s.t_rc_m.data());
    }
    b.n_pixel_residuals += 2;
  }
  if (s.hold_b1) {
    p.SetManifold(s.intrinsics.data(), new ceres::SubsetManifold(model::kIntrinsicCount, {model::b1}));
  }
  p.SetManifold(s.q_xyzw.data(), new ceres::EigenQuaternionManifold);
  b.n_free = static_cast<size_t>(model::kIntrinsicCount - (s.hold_b1 ? 1 : 0)) + 3;
  for (auto& point : s.points) {
    if (!p.HasParameterBlock(point.direction.data())) continue;
    p.SetManifold(point.direction.data(), new ceres::SphereManifold<3>);
    b.n_free += 2;
    if (kind == ModelKind::full) {
      if (point.prior && point.prior->sigma_m) {
        p.AddResidualBlock(new ceres::AutoDiffCostFunction<DistancePriorError, 1, 1>(
                               new DistancePriorError{point.prior->metres, *point.prior->sigma_m}),
                           nullptr, &point.distance_m);
        b.n_free += 1;
        b.n_priors += 1;
      } else {
        p.SetParameterBlockConstant(&point.distance_m);
      }
    }
  }
  if (kind == ModelKind::full) b.n_free += 3;
  return b;
}

ceres::Solver::Summary run(ceres::Problem& problem) {
  ceres::Solver::Options options;
  options.trust_region_strategy_type = ceres::LEVENBERG_MARQUARDT;
  options.linear_solver_type = ceres::DENSE_QR;
  options.max_num_iterations = 200;
  options.function_tolerance = 1e-12;
  options.parameter_tolerance = 1e-12;
  options.gradient_tolerance = 1e-14;
  options.num_threads = 1;
  ceres::Solver::Summary summary;
  ceres::Solve(options, &problem, &summary);
  return summary;
}

double median(std::vector<double> values) {
  if (values.empty()) return 0;
  const auto mid = values.begin() + static_cast<std::ptrdiff_t>(values.size() / 2);
  std::nth_element(values.begin(), mid, values.end());
  return *mid;
}

// Intrinsics covariance of a solved problem (ambient, 11x11) and of t_RC, scaled by `scale`.
struct Covariances {
  bool ok = false;
  Eigen::Matrix<double, 11, 11> intrinsics = Eigen::Matrix<double, 11, 11>::Zero();
  Eigen::Matrix3d t_rc = Eigen::Matrix3d::Zero();
  Eigen::Matrix<double, 11, 3> intrinsics_t = Eigen::Matrix<double, 11, 3>::Zero();
  std::vector<double> distance_var;
};

Covariances covariances(ceres::Problem& problem, State& s, ModelKind kind, double scale) {
  Covariances c;
  BlockCovariance::Pairs blocks = {{s.intrinsics.data(), s.intrinsics.data()}};
  if (kind == ModelKind::full) {
    blocks.push_back({s.t_rc_m.data(), s.t_rc_m.data()});
    blocks.push_back({s.intrinsics.data(), s.t_rc_m.data()});
    for (auto& point : s.points)
      if (problem.HasParameterBlock(&point.distance_m) && !problem.IsParameterBlockConstant(&point.distance_m))
        blocks.push_back({&point.distance_m, &point.distance_m});
  }
  const BlockCovariance covariance(problem, blocks, scale);
  if (!covariance.ok()) return c;
  constexpr int n = model::kIntrinsicCount;
  c.intrinsics = covariance.block(s.intrinsics.data(), n, s.intrinsics.data(), n);
  if (kind == ModelKind::full) {
    c.t_rc = covariance.block(s.t_rc_m.data(), 3, s.t_rc_m.data(), 3);
    c.intrinsics_t = covariance.block(s.intrinsics.data(), n, s.t_rc_m.data(), 3);
    for (auto& point : s.points) {
      double var = std::nan("");
      if (problem.HasParameterBlock(&point.distance_m) && !problem.IsParameterBlockConstant(&point.distance_m))
        var = covariance.block(&point.distance_m, 1, &point.distance_m, 1)(0, 0);
      c.distance_var.push_back(var);
    }
  }
  c.ok = true;
  return c;
}

// Correlation of ax and b1 from the problem's Jacobian (tangent space; the intrinsics have no
// manifold here, so their columns are 0..10). NaN when the normal matrix is singular.
double correlation_ax_b1(ceres::Problem& problem, State& s) {
  const Eigen::MatrixXd corr = tangent_correlations(problem, {s.intrinsics.data()});
  if (corr.rows() < model::kIntrinsicCount) return std::nan("");
  return corr(model::ax, model::b1);
}

std::string format(const char* fmt, double a, double b = 0) {
  char text[300];
  std::snprintf(text, sizeof text, fmt, a, b);
  return text;
}

}  // namespace

DistancePrior parse_distance_prior(const std::string& text) {
  const auto eq = text.find('=');
  if (eq == std::string::npos || eq == 0) throw Error(ErrorKind::usage, "--distance '" + text + "': expected ID=METRES[+-SIGMA]");
  DistancePrior prior;
  prior.point = text.substr(0, eq);
  std::string value = text.substr(eq + 1);
  const auto pm = value.find("+-");
  try {
    size_t used = 0;
    prior.metres = std::stod(value.substr(0, pm), &used);
    if (used != value.substr(0, pm).size()) throw std::invalid_argument("trailing");
    if (pm != std::string::npos) {
      const std::string sigma = value.substr(pm + 2);
      prior.sigma_m = std::stod(sigma, &used);
      if (used != sigma.size()) throw std::invalid_argument("trailing");
    }
  } catch (const std::logic_error&) {
    throw Error(ErrorKind::usage, "--distance '" + text + "': expected ID=METRES[+-SIGMA] with numbers in metres");
  }
  if (!(prior.metres > 0) || !std::isfinite(prior.metres) || (prior.sigma_m && !(*prior.sigma_m > 0)))
    throw Error(ErrorKind::usage, "--distance '" + text + "': distance and sigma must be positive");
  return prior;
}

CalibrationResult solve_rotary(const ObservationSet& set, const CameraSpec& camera, const SolveOptions& options) {
  const auto start = std::chrono::steady_clock::now();
  if (!(camera.pixel_pitch_um > 0) || !(camera.focal_mm > 0))
    throw Error(ErrorKind::usage, "pixel pitch and focal length must be positive");
  check_observations_fit_camera(set, camera);
  const auto& obs = set.observations;
  CalibrationResult result;
  result.model = options.model == ModelKind::paper ? "paper" : "full";
  result.camera = camera;
  result.source = set.source;

  State s;
  s.intrinsics = model::nominal_intrinsics(camera.width, camera.height, camera.pixel_pitch_um, camera.focal_mm);
  std::map<std::string, int> index_of;
  std::vector<int> point_of;
  for (const auto& o : obs) {
    auto [it, inserted] = index_of.emplace(o.point, static_cast<int>(s.points.size()));
    if (inserted) s.points.push_back(PointState{o.point, {0, 0, 1}, 1.0, std::nullopt});
    point_of.push_back(it->second);
  }
  for (const auto& d : options.distances) {
    auto it = index_of.find(d.point);
    if (it == index_of.end()) throw Error(ErrorKind::usage, "--distance names point '" + d.point + "', which has no observations");
    s.points[static_cast<size_t>(it->second)].prior = d;
  }
  const size_t n_parameters = 11 + 3 + 2 * s.points.size() + (options.model == ModelKind::full ? 3 : 0);
  check_observations_determine_model(set, n_parameters);

  if (options.model == ModelKind::full) {
    double nearest = 1e300, farthest = 0;
    for (const auto& point : s.points) {
      if (!point.prior) throw Error(ErrorKind::usage, "the full model needs --distance for point '" + point.id + "'");
      nearest = std::min(nearest, point.prior->metres);
      farthest = std::max(farthest, point.prior->metres);
    }
    // From one distance, t_z trades against focal length (a t_z / d) and t_x, t_y against R_RC
    // and the direction: the residuals cannot tell them apart.
    if (farthest < 1.1 * nearest) {
      throw Error(ErrorKind::solve_failed,
                  "the full model cannot estimate t_RC: all reference points are at about the same distance (" +
                      format("%.3g..%.3g m", nearest, farthest) +
                      "), where the camera offset is indistinguishable from focal length; add a point at another "
                      "measured distance (10% or more apart) or use --model paper");
    }
    for (auto& point : s.points) point.distance_m = point.prior->metres;
  } else if (!options.distances.empty()) {
    result.warnings.push_back("--distance values are not used by the paper model (t_RC = 0, unit directions)");
  }

  // Initial directions: the method's [0 0 1] for one point; for several points, each point's
  // direction from its observation nearest the table zero (R_RC = I, nominal intrinsics).
  if (s.points.size() > 1) {
    std::vector<double> best(s.points.size(), 1e300);
    for (size_t i = 0; i < obs.size(); ++i) {
      const double d2 = obs[i].psi_deg * obs[i].psi_deg + obs[i].phi_deg * obs[i].phi_deg;
      auto& point = s.points[static_cast<size_t>(point_of[i])];
      Eigen::Vector3d ray;
      if (d2 >= best[static_cast<size_t>(point_of[i])] || !model::unproject(s.intrinsics, obs[i].u, obs[i].v, &ray)) continue;
      best[static_cast<size_t>(point_of[i])] = d2;
      const Eigen::Vector3d dir =
          model::table_rotation(obs[i].psi_deg * kDegToRad, obs[i].phi_deg * kDegToRad).transpose() * ray;
      point.direction = {dir.x(), dir.y(), dir.z()};
    }
  }

  std::vector<bool> accepted(obs.size(), true);
  s.hold_b1 = !options.allow_b1;
  if (s.hold_b1) s.intrinsics[model::b1] = 0;

  // Pass 1: b1 free unless the data cannot separate it from ax.
  const State initial = s;
  Built built = build_problem(s, obs, point_of, accepted, options.model, 1.0, options.robust);
  ceres::Solver::Summary summary = run(*built.problem);
  int iterations = static_cast<int>(summary.iterations.size());
  if (!s.hold_b1) {
    const double corr = correlation_ax_b1(*built.problem, s);
    if (!std::isfinite(corr) || std::abs(corr) > options.b1_max_correlation) {
      result.warnings.push_back(
          std::isfinite(corr)
              ? format("b1 held at 0: it is degenerate with ax in this data (correlation %.6f); ax absorbs it", corr)
              : std::string("b1 held at 0: with it free the normal equations are singular (b1 is degenerate with "
                            "ax: b1 x_n only rescales u like ax does); ax absorbs it"));
      s = initial;
      s.hold_b1 = true;
      s.intrinsics[model::b1] = 0;
      built = build_problem(s, obs, point_of, accepted, options.model, 1.0, options.robust);
      summary = run(*built.problem);
      iterations += static_cast<int>(summary.iterations.size());
    }
  }
  if (s.hold_b1) result.held.push_back("b1");

  auto residuals_of = [&](const State& state, std::vector<Eigen::Vector2d>* out) {
    out->assign(obs.size(), Eigen::Vector2d::Constant(std::nan("")));
    for (size_t i = 0; i < obs.size(); ++i) {
      const auto& point = state.points[static_cast<size_t>(point_of[i])];
      const double scale = options.model == ModelKind::full ? point.distance_m : 1.0;
      const Eigen::Vector3d p = point_in_camera<double>(state.q_xyzw.data(), point.direction.data(), scale,
                                                         options.model == ModelKind::full ? state.t_rc_m.data() : nullptr,
                                                         obs[i].psi_deg * kDegToRad, obs[i].phi_deg * kDegToRad);
      double uv[2];
      if (model::project(state.intrinsics.data(), p.data(), uv)) (*out)[i] = {uv[0] - obs[i].u, uv[1] - obs[i].v};
    }
  };

  // Pass 2: iterative k-sigma rejection with a MAD scale (robust to the outliers themselves).
  std::vector<Eigen::Vector2d> res;
  if (options.robust) {
    for (int round = 0; round < 8; ++round) {
      residuals_of(s, &res);
      std::vector<double> magnitudes;
      for (size_t i = 0; i < obs.size(); ++i)
        if (accepted[i]) magnitudes.push_back(std::abs(res[i].x())), magnitudes.push_back(std::abs(res[i].y()));
      const double sigma = 1.4826 * median(magnitudes);
      std::vector<bool> next(obs.size());
      for (size_t i = 0; i < obs.size(); ++i) next[i] = std::isfinite(res[i].x()) && res[i].norm() <= options.reject_k_sigma * sigma;
      if (next == accepted && round > 0) break;
      accepted = next;
      built = build_problem(s, obs, point_of, accepted, options.model, 1.0, false);
      summary = run(*built.problem);
      iterations += static_cast<int>(summary.iterations.size());
    }
  }

  // Pass 3: pixels weighted by 1 / sigma_px, then the covariance.
  const double ssr_px = 2.0 * summary.final_cost;
  const double dof = static_cast<double>(built.n_pixel_residuals + built.n_priors) - static_cast<double>(built.n_free);
  if (!(dof > 0)) throw Error(ErrorKind::solve_failed, set.source + ": no degrees of freedom left after rejection");
  const double sigma_px = options.known_sigma_px ? *options.known_sigma_px : std::max(std::sqrt(ssr_px / dof), 1e-9);
  built = build_problem(s, obs, point_of, accepted, options.model, 1.0 / sigma_px, false);
  summary = run(*built.problem);
  iterations += static_cast<int>(summary.iterations.size());
  if (summary.termination_type == ceres::FAILURE || summary.termination_type == ceres::USER_FAILURE)
    throw Error(ErrorKind::solve_failed, set.source + ": the solve failed: " + summary.message);
  if (summary.termination_type != ceres::CONVERGENCE)
    result.warnings.push_back("the solver stopped before converging: " + summary.message);
  // sigma^2 = SSR / (m - n), in weighted units (1 when the noise is known).
  const double scale = options.known_sigma_px ? 1.0 : 2.0 * summary.final_cost / dof;

  // Results.
  const Eigen::Quaterniond q(s.q_xyzw[3], s.q_xyzw[0], s.q_xyzw[1], s.q_xyzw[2]);
  result.intrinsics = s.intrinsics;
  result.R_rc = q.normalized().toRotationMatrix();
  for (auto& point : s.points) {
    ReferencePointResult p;
    p.id = point.id;
    p.direction = Eigen::Vector3d(point.direction[0], point.direction[1], point.direction[2]).normalized();
    if (options.model == ModelKind::full) p.distance_m = point.distance_m;
    else if (point.prior) p.distance_m = point.prior->metres;
    result.points.push_back(p);
  }
  if (options.model == ModelKind::full) result.t_rc_mm = Eigen::Vector3d(s.t_rc_m[0], s.t_rc_m[1], s.t_rc_m[2]) * 1000.0;

  residuals_of(s, &res);
  double su = 0, sv = 0, sa = 0;
  size_t n = 0;
  for (size_t i = 0; i < obs.size(); ++i) {
    ObservationResidual r{obs[i].point, obs[i].psi_deg, obs[i].phi_deg, obs[i].u, obs[i].v, res[i].x(), res[i].y(), !accepted[i]};
    result.residuals.push_back(r);
    if (!accepted[i]) continue;
    su += r.du * r.du, sv += r.dv * r.dv;
    sa += std::pow(r.du / s.intrinsics[model::ax], 2) + std::pow(r.dv / s.intrinsics[model::ay], 2);
    ++n;
  }
  result.n_observations = obs.size();
  result.n_rejected = obs.size() - n;
  result.rms_u_px = std::sqrt(su / static_cast<double>(n));
  result.rms_v_px = std::sqrt(sv / static_cast<double>(n));
  // Per coordinate, like rms_px and the method (0.06 px at a = 4562 px is 2.7 arcsec).
  result.angular_rms_arcsec = std::sqrt(sa / (2.0 * static_cast<double>(n))) * kRadToArcsec;
  if (result.n_rejected > 0) {
    const double share = static_cast<double>(result.n_rejected) / static_cast<double>(obs.size());
    std::string text = format("%.0f observations rejected (%.1f%%):", static_cast<double>(result.n_rejected), 100.0 * share);
    if (share > 0.03) text = "many rejected: " + text;
    size_t listed = 0;
    for (size_t i = 0; i < obs.size() && listed < 20; ++i)
      if (!accepted[i]) text += " line " + std::to_string(obs[i].line), ++listed;
    if (result.n_rejected > listed) text += " ...";
    result.warnings.push_back(text);
  }

  result.std.fill(std::nan(""));
  if (options.compute_covariance) {
    const Covariances c = covariances(*built.problem, s, options.model, scale);
    if (!c.ok) {
      result.warnings.push_back("the covariance is rank deficient: the data do not determine every parameter");
    } else {
      fill_uncertainty(result, c.intrinsics, options.model == ModelKind::full ? &c.t_rc : nullptr,
                       options.model == ModelKind::full ? &c.intrinsics_t : nullptr);
      if (options.model == ModelKind::full) {
        for (size_t k = 0; k < result.points.size(); ++k)
          if (std::isfinite(c.distance_var[k])) result.points[k].distance_std_m = std::sqrt(c.distance_var[k]);
      }
    }
  }
  if (std::max(result.rms_u_px, result.rms_v_px) > 1.0)
    result.warnings.push_back(format("poor fit: residual RMS %.2f / %.2f px (u / v)", result.rms_u_px, result.rms_v_px));

  result.solver.iterations = iterations;
  result.solver.final_cost = summary.final_cost;
  result.solver.converged = summary.termination_type == ceres::CONVERGENCE;
  result.solver.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return result;
}

bool predict_observation(const CalibrationResult& result, const Observation& o, double uv[2]) {
  const ReferencePointResult* point = nullptr;
  for (const auto& p : result.points)
    if (p.id == o.point) point = &p;
  if (point == nullptr) return false;
  const bool full = result.t_rc_mm.has_value() && point->distance_m.has_value();
  const Eigen::Quaterniond q(result.R_rc);
  const std::array<double, 4> q_xyzw{q.x(), q.y(), q.z(), q.w()};
  const std::array<double, 3> dir{point->direction.x(), point->direction.y(), point->direction.z()};
  std::array<double, 3> t{0, 0, 0};
  if (full) t = {result.t_rc_mm->x() / 1000.0, result.t_rc_mm->y() / 1000.0, result.t_rc_mm->z() / 1000.0};
  const Eigen::Vector3d p = point_in_camera<double>(q_xyzw.data(), dir.data(), full ? *point->distance_m : 1.0,
                                                     full ? t.data() : nullptr, o.psi_deg * kDegToRad, o.phi_deg * kDegToRad);
  return model::project(result.intrinsics.data(), p.data(), uv);
}

}  // namespace goniocal::calib
