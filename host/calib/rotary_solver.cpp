// The rotary-table solve. Pass structure (each pass a Ceres LM solve from the previous values):
//   1. intrinsics with b1 free (Cauchy loss when robust); if the covariance shows b1 inseparable
//      from ax, hold b1 = 0 and solve again (say so in warnings); the table errors held at 0;
//   1b. the table errors (issue 15) the data separate from the camera (multiple correlation at
//      the pass-1 solution below options.table_max_correlation) are freed and solved for;
//   2. robust only: reject observations beyond k sigma (MAD scale) and re-solve until stable;
//   3. weight the pixels by 1 / sigma_px (so distance priors balance correctly), solve, and take
//      the covariance scaled by sigma^2 = SSR / (m - n).
#include "calib/rotary_solver.h"

#include <ceres/ceres.h>

#include <Eigen/Geometry>
#include <Eigen/LU>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <map>
#include <memory>
#include <sstream>

#include "calib/uncertainty.h"
#include "io/error.h"
#include "model/table_model.h"

namespace goniocal::calib {
namespace {

using model::kDegToRad;
using model::kRadToArcsec;

// The table block: {non-orthogonality delta (rad), psi encoder scale relative to phi's}.
constexpr int kTableSize = 2;
constexpr int kTableDelta = 0, kTableScale = 1;

// p_C = R_RC R_i (scale * direction) + t_RC, the equation (6), with the table errors of
// model/table_model.h: R_i = Ry(phi) N(delta) Rx(psi (1 + s_psi)).
template <typename T>
Eigen::Matrix<T, 3, 1> point_in_camera(const T* quaternion_xyzw, const T* direction, const T& scale, const T* t_rc,
                                       const T* table, double psi_rad, double phi_rad) {
  Eigen::Map<const Eigen::Quaternion<T>> r_rc(quaternion_xyzw);
  Eigen::Map<const Eigen::Matrix<T, 3, 1>> p_r0(direction);
  const Eigen::Matrix<T, 3, 3> r_i =
      model::table_rotation<T>(T(psi_rad) * (T(1) + table[kTableScale]), T(phi_rad), table[kTableDelta]);
  Eigen::Matrix<T, 3, 1> p = r_rc * (r_i * (p_r0 * scale));
  if (t_rc != nullptr) p += Eigen::Map<const Eigen::Matrix<T, 3, 1>>(t_rc);
  return p;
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
  bool operator()(const T* intr, const T* q, const T* dir, const T* table, T* residual) const {
    return weighted_pixel_residual(intr, point_in_camera<T>(q, dir, T(1), nullptr, table, psi, phi), u, v, weight, residual);
  }
};

// Full model: p_R0 = distance * unit direction, plus t_RC (metres).
struct FullObservationError {
  double psi, phi, u, v, weight;
  template <typename T>
  bool operator()(const T* intr, const T* q, const T* dir, const T* distance, const T* t_rc, const T* table,
                  T* residual) const {
    return weighted_pixel_residual(intr, point_in_camera<T>(q, dir, distance[0], t_rc, table, psi, phi), u, v, weight,
                                   residual);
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

// One mount of the camera: its own R_RC (and t_RC in the full model).
struct MountState {
  int id = 0;
  std::array<double, 4> q_xyzw{0, 0, 0, 1};
  std::array<double, 3> t_rc_m{0, 0, 0};
};

struct State {
  model::Intrinsics intrinsics{};
  std::vector<MountState> mounts;
  std::vector<PointState> points;
  std::array<double, kTableSize> table{0, 0};
  bool hold_b1 = false;
  bool free_delta = false, free_scale = false;  // table errors estimated
};

// Each observation's point and mount (indices into State::points / mounts).
struct Index {
  std::vector<int> point_of, mount_of;
};

struct Built {
  std::unique_ptr<ceres::Problem> problem;
  size_t n_free = 0;
  size_t n_priors = 0;
  size_t n_pixel_residuals = 0;
};

Built build_problem(State& s, const std::vector<Observation>& obs, const Index& index, const std::vector<bool>& accepted,
                    ModelKind kind, double weight, bool cauchy) {
  Built b;
  b.problem = std::make_unique<ceres::Problem>();
  ceres::Problem& p = *b.problem;
  ceres::LossFunction* loss = cauchy ? new ceres::CauchyLoss(1.0 * weight) : nullptr;
  for (size_t i = 0; i < obs.size(); ++i) {
    if (!accepted[i]) continue;
    const Observation& o = obs[i];
    PointState& point = s.points[static_cast<size_t>(index.point_of[i])];
    MountState& mount = s.mounts[static_cast<size_t>(index.mount_of[i])];
    const double psi = o.psi_deg * kDegToRad, phi = o.phi_deg * kDegToRad;
    if (kind == ModelKind::paper) {
      p.AddResidualBlock(new ceres::AutoDiffCostFunction<PaperObservationError, 2, 11, 4, 3, kTableSize>(
                             new PaperObservationError{psi, phi, o.u, o.v, weight}),
                         loss, s.intrinsics.data(), mount.q_xyzw.data(), point.direction.data(), s.table.data());
    } else {
      p.AddResidualBlock(new ceres::AutoDiffCostFunction<FullObservationError, 2, 11, 4, 3, 1, 3, kTableSize>(
                             new FullObservationError{psi, phi, o.u, o.v, weight}),
                         loss, s.intrinsics.data(), mount.q_xyzw.data(), point.direction.data(), &point.distance_m,
                         mount.t_rc_m.data(), s.table.data());
    }
    b.n_pixel_residuals += 2;
  }
  if (s.hold_b1) {
    p.SetManifold(s.intrinsics.data(), new ceres::SubsetManifold(model::kIntrinsicCount, {model::b1}));
  }
  b.n_free = static_cast<size_t>(model::kIntrinsicCount - (s.hold_b1 ? 1 : 0));
  for (auto& mount : s.mounts) {
    if (!p.HasParameterBlock(mount.q_xyzw.data())) continue;
    p.SetManifold(mount.q_xyzw.data(), new ceres::EigenQuaternionManifold);
    b.n_free += kind == ModelKind::full ? 6 : 3;
  }
  if (!s.free_delta && !s.free_scale) {
    p.SetParameterBlockConstant(s.table.data());
  } else if (!s.free_delta || !s.free_scale) {
    p.SetManifold(s.table.data(), new ceres::SubsetManifold(kTableSize, {s.free_delta ? kTableScale : kTableDelta}));
  }
  b.n_free += (s.free_delta ? 1 : 0) + (s.free_scale ? 1 : 0);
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

// Intrinsics covariance of a solved problem (ambient, 11x11), of the first mount's t_RC and of
// the table errors, scaled by `scale`.
struct Covariances {
  bool ok = false;
  Eigen::Matrix<double, 11, 11> intrinsics = Eigen::Matrix<double, 11, 11>::Zero();
  Eigen::Matrix3d t_rc = Eigen::Matrix3d::Zero();
  Eigen::Matrix<double, 11, 3> intrinsics_t = Eigen::Matrix<double, 11, 3>::Zero();
  std::vector<double> distance_var;
  Eigen::Matrix2d table = Eigen::Matrix2d::Zero();
};

Covariances covariances(ceres::Problem& problem, State& s, ModelKind kind, double scale) {
  Covariances c;
  double* t_rc = s.mounts.front().t_rc_m.data();
  const bool table_free = s.free_delta || s.free_scale;
  BlockCovariance::Pairs blocks = {{s.intrinsics.data(), s.intrinsics.data()}};
  if (table_free) blocks.push_back({s.table.data(), s.table.data()});
  if (kind == ModelKind::full) {
    blocks.push_back({t_rc, t_rc});
    blocks.push_back({s.intrinsics.data(), t_rc});
    for (auto& point : s.points)
      if (problem.HasParameterBlock(&point.distance_m) && !problem.IsParameterBlockConstant(&point.distance_m))
        blocks.push_back({&point.distance_m, &point.distance_m});
  }
  const BlockCovariance covariance(problem, blocks, scale);
  if (!covariance.ok()) return c;
  constexpr int n = model::kIntrinsicCount;
  c.intrinsics = covariance.block(s.intrinsics.data(), n, s.intrinsics.data(), n);
  if (table_free) c.table = covariance.block(s.table.data(), kTableSize, s.table.data(), kTableSize);
  if (kind == ModelKind::full) {
    c.t_rc = covariance.block(t_rc, 3, t_rc, 3);
    c.intrinsics_t = covariance.block(s.intrinsics.data(), n, t_rc, 3);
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

// A mount's roll about the optical axis from the data: with R_RC = I the spot moves along -u as
// phi turns and along +v as psi turns; a least-squares fit u, v = a + b psi + c phi per point of
// the mount gives the directions it really moves in, and the 2-D rotation closest to mapping the
// ideal directions onto them is the roll. 0 when no point has three positions spanning both axes.
double roll_from_data(const std::vector<Observation>& obs, const Index& index, int mount, size_t n_points) {
  std::vector<Eigen::Matrix3d> normal(n_points, Eigen::Matrix3d::Zero());
  std::vector<Eigen::Matrix<double, 3, 2>> right(n_points, Eigen::Matrix<double, 3, 2>::Zero());
  for (size_t i = 0; i < obs.size(); ++i) {
    if (index.mount_of[i] != mount) continue;
    const Eigen::Vector3d x(1, obs[i].psi_deg * kDegToRad, obs[i].phi_deg * kDegToRad);
    const auto k = static_cast<size_t>(index.point_of[i]);
    normal[k] += x * x.transpose();
    right[k] += x * Eigen::RowVector2d(obs[i].u, obs[i].v);
  }
  double dot = 0, cross = 0;
  for (size_t k = 0; k < n_points; ++k) {
    const Eigen::FullPivLU<Eigen::Matrix3d> lu(normal[k]);
    if (lu.rank() < 3) continue;
    const Eigen::Matrix<double, 3, 2> slopes = lu.solve(right[k]);  // rows: intercept, d/dpsi, d/dphi
    const Eigen::Vector2d by_psi = slopes.row(1).transpose(), by_phi = slopes.row(2).transpose();
    // Ideal directions (0, 1) for psi and (-1, 0) for phi, weighted by how far the spot moved.
    dot += by_psi.y() - by_phi.x();
    cross += -by_psi.x() - by_phi.y();
  }
  return dot == 0 && cross == 0 ? 0.0 : std::atan2(cross, dot);
}

// Initial R_RC of each mount and directions of the points: each mount's roll from the data (so a
// wrong or missing roll_deg does not matter); the method's [0 0 1] for one point, for several each
// point's direction from its observation nearest the table zero (nominal intrinsics); a mount
// other than the first then turns so that its observation nearest the zero is where it predicts.
void initialise_geometry(State& s, const std::vector<Observation>& obs, const Index& index) {
  for (size_t m = 0; m < s.mounts.size(); ++m) {
    const double roll = roll_from_data(obs, index, static_cast<int>(m), s.points.size());
    const Eigen::Quaterniond q(Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitZ()));
    s.mounts[m].q_xyzw = {q.x(), q.y(), q.z(), q.w()};
  }
  auto r_rc = [&](size_t m) {
    const auto& q = s.mounts[m].q_xyzw;
    return Eigen::Quaterniond(q[3], q[0], q[1], q[2]).toRotationMatrix();
  };
  auto table = [&](size_t i) { return model::table_rotation(obs[i].psi_deg * kDegToRad, obs[i].phi_deg * kDegToRad); };
  // The observation of each (point or mount) nearest the table zero that unprojects.
  auto nearest_zero = [&](const std::vector<int>& group_of, size_t n_groups, int only_mount) {
    std::vector<std::optional<size_t>> best(n_groups);
    std::vector<double> best_d2(n_groups, 1e300);
    for (size_t i = 0; i < obs.size(); ++i) {
      if (only_mount >= 0 && index.mount_of[i] != only_mount) continue;
      const auto g = static_cast<size_t>(group_of[i]);
      const double d2 = obs[i].psi_deg * obs[i].psi_deg + obs[i].phi_deg * obs[i].phi_deg;
      if (d2 < best_d2[g]) best_d2[g] = d2, best[g] = i;
    }
    return best;
  };
  if (s.points.size() > 1) {
    // Each point from the first mount that saw it.
    std::vector<bool> placed(s.points.size(), false);
    for (size_t m = 0; m < s.mounts.size(); ++m) {
      const auto best = nearest_zero(index.point_of, s.points.size(), static_cast<int>(m));
      for (size_t k = 0; k < s.points.size(); ++k) {
        Eigen::Vector3d ray;
        if (placed[k] || !best[k] || !model::unproject(s.intrinsics, obs[*best[k]].u, obs[*best[k]].v, &ray)) continue;
        const Eigen::Vector3d dir = table(*best[k]).transpose() * r_rc(m).transpose() * ray;
        s.points[k].direction = {dir.x(), dir.y(), dir.z()};
        placed[k] = true;
      }
    }
  }
  const auto best = nearest_zero(index.mount_of, s.mounts.size(), -1);
  for (size_t m = 1; m < s.mounts.size(); ++m) {
    Eigen::Vector3d ray;
    if (!best[m] || !model::unproject(s.intrinsics, obs[*best[m]].u, obs[*best[m]].v, &ray)) continue;
    const auto& d = s.points[static_cast<size_t>(index.point_of[*best[m]])].direction;
    const Eigen::Vector3d predicted = r_rc(m) * table(*best[m]) * Eigen::Vector3d(d[0], d[1], d[2]).normalized();
    const Eigen::Quaterniond q = (Eigen::Quaterniond::FromTwoVectors(predicted, ray) * Eigen::Quaterniond(r_rc(m))).normalized();
    s.mounts[m].q_xyzw = {q.x(), q.y(), q.z(), q.w()};
  }
}

// Decides which table errors to estimate (pass 1b): each candidate's multiple correlation with
// every other free parameter at the current solution. Returns the warnings to give; throws
// Error(solve_failed) when an error asked for explicitly cannot be separated.
std::vector<std::string> choose_table_errors(State& s, const std::vector<Observation>& obs, const Index& index,
                                             const std::vector<bool>& accepted, const SolveOptions& options) {
  const TableErrorChoice& choice = options.table_errors;
  State probe = s;
  probe.free_delta = choice.automatic || choice.nonorthogonality;
  probe.free_scale = choice.automatic || choice.encoder_scale;
  std::vector<std::string> warnings;
  double corr_delta = std::nan(""), corr_scale = std::nan("");
  if (probe.free_delta || probe.free_scale) {
    Built built = build_problem(probe, obs, index, accepted, options.model, 1.0, false);
    const Eigen::VectorXd corr = multiple_correlations(*built.problem, probe.table.data());
    int column = 0;
    if (probe.free_delta) corr_delta = column < corr.size() ? corr(column++) : std::nan("");
    if (probe.free_scale) corr_scale = column < corr.size() ? corr(column++) : std::nan("");
  }
  const double limit = options.table_max_correlation;
  auto separable = [limit](double corr) { return std::isfinite(corr) && std::abs(corr) < limit; };
  auto correlation_text = [](double corr) {
    return std::isfinite(corr) ? "multiple correlation " + format("%.6f", corr) : std::string("singular normal equations");
  };
  const std::string mounts = std::to_string(s.mounts.size()) + (s.mounts.size() == 1 ? " mount" : " mounts");
  if (probe.free_delta && !separable(corr_delta) && !choice.automatic)
    throw Error(ErrorKind::solve_failed,
                "--table-errors nonorthogonality: this data (" + mounts +
                    ") cannot separate the table's non-orthogonality from the camera's b2 (" + correlation_text(corr_delta) +
                    "): one mount, or mounts rolled by 0 or 180 degrees, do not; add a mount rolled by 90 degrees about "
                    "the optical axis");
  if (probe.free_scale && !separable(corr_scale) && !choice.automatic)
    throw Error(ErrorKind::solve_failed,
                "--table-errors encoder-scale: this data (" + mounts +
                    ") cannot separate the psi encoder's scale from the camera's ay / ax (" + correlation_text(corr_scale) +
                    "): one mount, or mounts rolled by 0 or 180 degrees, do not; add a mount rolled by 90 degrees about "
                    "the optical axis");
  s.free_delta = probe.free_delta && separable(corr_delta);
  s.free_scale = probe.free_scale && separable(corr_scale);
  if (!s.free_delta) {
    std::string why = probe.free_delta ? "this data (" + mounts + ") cannot tell it from b2 (" + correlation_text(corr_delta) + ")"
                                       : std::string("not asked for (--table-errors)");
    warnings.push_back("table non-orthogonality not estimated: " + why +
                       "; b2 then includes the table's non-orthogonality (10 arcsec moves b2 by about -4.8e-5). A second "
                       "mount of the camera rolled by 90 degrees about its optical axis separates them");
  }
  if (!s.free_scale && probe.free_scale && s.mounts.size() > 1)
    warnings.push_back("psi encoder scale not estimated: this data (" + mounts + ") cannot tell it from ay / ax (" +
                       correlation_text(corr_scale) + "); ay / ax then includes the encoders' scale difference");
  return warnings;
}

}  // namespace

TableErrorChoice parse_table_errors(const std::string& text) {
  TableErrorChoice choice;
  if (text == "auto") return choice;
  choice.automatic = false;
  if (text == "none") return choice;
  std::string item;
  std::istringstream in(text);
  while (std::getline(in, item, ',')) {
    if (item == "nonorthogonality") choice.nonorthogonality = true;
    else if (item == "encoder-scale") choice.encoder_scale = true;
    else
      throw Error(ErrorKind::usage, "--table-errors '" + text + "': '" + item +
                                        "' is not one of nonorthogonality, encoder-scale (or use auto / none)");
  }
  if (!choice.nonorthogonality && !choice.encoder_scale)
    throw Error(ErrorKind::usage, "--table-errors '" + text + "': expected auto, none or a list of nonorthogonality, encoder-scale");
  return choice;
}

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
  std::map<int, int> mount_index;
  for (int mount : mounts_of(obs)) {
    mount_index.emplace(mount, static_cast<int>(s.mounts.size()));
    s.mounts.push_back(MountState{mount, {0, 0, 0, 1}, {0, 0, 0}});
  }
  Index index;
  for (const auto& o : obs) {
    auto [it, inserted] = index_of.emplace(o.point, static_cast<int>(s.points.size()));
    if (inserted) s.points.push_back(PointState{o.point, {0, 0, 1}, 1.0, std::nullopt});
    index.point_of.push_back(it->second);
    index.mount_of.push_back(mount_index.at(o.mount));
  }
  result.n_mounts = static_cast<int>(s.mounts.size());
  for (const auto& d : options.distances) {
    auto it = index_of.find(d.point);
    if (it == index_of.end()) throw Error(ErrorKind::usage, "--distance names point '" + d.point + "', which has no observations");
    s.points[static_cast<size_t>(it->second)].prior = d;
  }
  const size_t n_parameters =
      11 + (options.model == ModelKind::full ? 6 : 3) * s.mounts.size() + 2 * s.points.size();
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

  initialise_geometry(s, obs, index);

  std::vector<bool> accepted(obs.size(), true);
  s.hold_b1 = !options.allow_b1;
  if (s.hold_b1) s.intrinsics[model::b1] = 0;

  // Pass 1: b1 free unless the data cannot separate it from ax.
  const State initial = s;
  Built built = build_problem(s, obs, index, accepted, options.model, 1.0, options.robust);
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
      built = build_problem(s, obs, index, accepted, options.model, 1.0, options.robust);
      summary = run(*built.problem);
      iterations += static_cast<int>(summary.iterations.size());
    }
  }
  if (s.hold_b1) result.held.push_back("b1");

  // Pass 1b: the table errors the data separate from the camera.
  for (auto& note : choose_table_errors(s, obs, index, accepted, options)) result.warnings.push_back(std::move(note));
  if (s.free_delta || s.free_scale) {
    built = build_problem(s, obs, index, accepted, options.model, 1.0, options.robust);
    summary = run(*built.problem);
    iterations += static_cast<int>(summary.iterations.size());
  }

  auto residuals_of = [&](const State& state, std::vector<Eigen::Vector2d>* out) {
    out->assign(obs.size(), Eigen::Vector2d::Constant(std::nan("")));
    for (size_t i = 0; i < obs.size(); ++i) {
      const auto& point = state.points[static_cast<size_t>(index.point_of[i])];
      const auto& mount = state.mounts[static_cast<size_t>(index.mount_of[i])];
      const double scale = options.model == ModelKind::full ? point.distance_m : 1.0;
      const Eigen::Vector3d p = point_in_camera<double>(mount.q_xyzw.data(), point.direction.data(), scale,
                                                         options.model == ModelKind::full ? mount.t_rc_m.data() : nullptr,
                                                         state.table.data(), obs[i].psi_deg * kDegToRad,
                                                         obs[i].phi_deg * kDegToRad);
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
      built = build_problem(s, obs, index, accepted, options.model, 1.0, false);
      summary = run(*built.problem);
      iterations += static_cast<int>(summary.iterations.size());
    }
  }

  // Pass 3: pixels weighted by 1 / sigma_px, then the covariance.
  const double ssr_px = 2.0 * summary.final_cost;
  const double dof = static_cast<double>(built.n_pixel_residuals + built.n_priors) - static_cast<double>(built.n_free);
  if (!(dof > 0)) throw Error(ErrorKind::solve_failed, set.source + ": no degrees of freedom left after rejection");
  const double sigma_px = options.known_sigma_px ? *options.known_sigma_px : std::max(std::sqrt(ssr_px / dof), 1e-9);
  built = build_problem(s, obs, index, accepted, options.model, 1.0 / sigma_px, false);
  summary = run(*built.problem);
  iterations += static_cast<int>(summary.iterations.size());
  if (summary.termination_type == ceres::FAILURE || summary.termination_type == ceres::USER_FAILURE)
    throw Error(ErrorKind::solve_failed, set.source + ": the solve failed: " + summary.message);
  if (summary.termination_type != ceres::CONVERGENCE)
    result.warnings.push_back("the solver stopped before converging: " + summary.message);
  // sigma^2 = SSR / (m - n), in weighted units (1 when the noise is known).
  const double scale = options.known_sigma_px ? 1.0 : 2.0 * summary.final_cost / dof;

  // Results.
  result.intrinsics = s.intrinsics;
  for (const auto& mount : s.mounts) {
    MountResult m;
    m.mount = mount.id;
    m.R_rc = Eigen::Quaterniond(mount.q_xyzw[3], mount.q_xyzw[0], mount.q_xyzw[1], mount.q_xyzw[2]).normalized().toRotationMatrix();
    if (options.model == ModelKind::full) m.t_rc_mm = Eigen::Vector3d(mount.t_rc_m[0], mount.t_rc_m[1], mount.t_rc_m[2]) * 1000.0;
    result.mounts.push_back(m);
  }
  result.R_rc = result.mounts.front().R_rc;
  result.t_rc_mm = result.mounts.front().t_rc_mm;
  if (result.mounts.size() == 1) result.mounts.clear();
  result.table.errors.nonorthogonality_rad = s.table[kTableDelta];
  result.table.errors.psi.scale = s.table[kTableScale];
  result.table.nonorthogonality_estimated = s.free_delta;
  result.table.encoder_scale_estimated = s.free_scale;
  for (auto& point : s.points) {
    ReferencePointResult p;
    p.id = point.id;
    p.direction = Eigen::Vector3d(point.direction[0], point.direction[1], point.direction[2]).normalized();
    if (options.model == ModelKind::full) p.distance_m = point.distance_m;
    else if (point.prior) p.distance_m = point.prior->metres;
    result.points.push_back(p);
  }

  residuals_of(s, &res);
  double su = 0, sv = 0, sa = 0;
  size_t n = 0;
  for (size_t i = 0; i < obs.size(); ++i) {
    ObservationResidual r{obs[i].point, obs[i].psi_deg, obs[i].phi_deg, obs[i].u,       obs[i].v,
                          res[i].x(),   res[i].y(),    !accepted[i],  obs[i].mount};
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
      if (s.free_delta) result.table.nonorthogonality_std_arcsec = std::sqrt(c.table(kTableDelta, kTableDelta)) * kRadToArcsec;
      if (s.free_scale) result.table.encoder_scale_psi_std_ppm = std::sqrt(c.table(kTableScale, kTableScale)) * 1e6;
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
  Eigen::Matrix3d r_rc = result.R_rc;
  std::optional<Eigen::Vector3d> t_rc_mm = result.t_rc_mm;
  if (!result.mounts.empty()) {
    const auto mount = std::find_if(result.mounts.begin(), result.mounts.end(), [&](const MountResult& m) { return m.mount == o.mount; });
    if (mount == result.mounts.end()) return false;
    r_rc = mount->R_rc, t_rc_mm = mount->t_rc_mm;
  }
  const bool full = t_rc_mm.has_value() && point->distance_m.has_value();
  const Eigen::Vector3d p_r0 = point->direction * (full ? *point->distance_m : 1.0);
  Eigen::Vector3d p = r_rc * model::table_point(result.table.errors, o.psi_deg * kDegToRad, o.phi_deg * kDegToRad, p_r0);
  if (full) p += *t_rc_mm / 1000.0;
  return model::project(result.intrinsics.data(), p.data(), uv);
}

}  // namespace goniocal::calib
