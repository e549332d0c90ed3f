#include "report/projection_uncertainty.h"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>

#include "io/error.h"

namespace goniocal::report {

std::optional<ParameterCovariance> parameter_covariance(const calib::CalibrationResult& r) {
  const auto n = static_cast<Eigen::Index>(r.correlation_names.size());
  if (n == 0 || r.correlation.rows() != n || r.correlation.cols() != n) return std::nullopt;
  // The covariance's own std where a result keeps more than one estimate (chessboard).
  const model::Intrinsics& sd = r.std_covariance ? *r.std_covariance : r.std;
  Eigen::VectorXd s(n);
  for (Eigen::Index a = 0; a < n; ++a) {
    const std::string& name = r.correlation_names[static_cast<size_t>(a)];
    if (const auto k = model::intrinsic_index(name)) s(a) = sd[static_cast<size_t>(*k)];
    else if (name.size() == 3 && name.rfind("t_", 0) == 0 && r.t_rc_std_mm)
      s(a) = (*r.t_rc_std_mm)(name[2] - 'x') / 1000.0;
    else return std::nullopt;
    if (!std::isfinite(s(a)) || s(a) < 0) return std::nullopt;
  }
  ParameterCovariance c{r.correlation_names, Eigen::MatrixXd(n, n)};
  for (Eigen::Index a = 0; a < n; ++a)
    for (Eigen::Index b = 0; b < n; ++b) {
      const double rho = a == b ? 1.0 : r.correlation(a, b);
      c.covariance(a, b) = (std::isfinite(rho) ? rho : 0.0) * s(a) * s(b);
    }
  return c;
}

std::optional<double> working_distance_m(const calib::CalibrationResult& r) {
  if (!r.t_rc_mm) return std::nullopt;
  double sum = 0;
  int n = 0;
  for (const auto& p : r.points)
    if (p.distance_m && *p.distance_m > 0) sum += *p.distance_m, ++n;
  if (n == 0) return std::nullopt;
  return sum / n;
}

ProjectionUncertainty::ProjectionUncertainty(const calib::CalibrationResult& result)
    : result_(result), distance_m_(working_distance_m(result)) {
  auto sigma = parameter_covariance(result);
  if (!sigma) throw Error(ErrorKind::bad_input, "projection uncertainty: the result carries no covariance of its parameters");
  sigma_ = std::move(*sigma);
  for (const auto& name : sigma_.names) {
    const auto k = model::intrinsic_index(name);
    intrinsic_of_.push_back(k ? *k : -1 - (name[2] - 'x'));
  }
  // The rotation R_RC takes up: fitted over the observed pixels (every k-th, at most ~400), or a
  // grid of the image for a result without residuals.
  std::vector<std::array<double, 2>> pixels;
  std::vector<const calib::ObservationResidual*> accepted;
  for (const auto& o : result.residuals)
    if (!o.rejected) accepted.push_back(&o);
  const size_t stride = std::max<size_t>(1, accepted.size() / 400);
  for (size_t k = 0; k < accepted.size(); k += stride) pixels.push_back({accepted[k]->u, accepted[k]->v});
  if (pixels.size() < 3)
    for (int i = 0; i < 11; ++i)
      for (int j = 0; j < 11; ++j) pixels.push_back({(result.camera.width - 1.0) * i / 10.0, (result.camera.height - 1.0) * j / 10.0});
  const auto n = static_cast<Eigen::Index>(sigma_.names.size());
  Eigen::Matrix3d normal = Eigen::Matrix3d::Zero();
  Eigen::MatrixXd right = Eigen::MatrixXd::Zero(3, n);
  for (const auto& p : pixels) {
    Eigen::MatrixXd d_q_d_theta;
    Eigen::Matrix<double, 2, 3> d_q_d_w;
    if (!jacobians(p[0], p[1], &d_q_d_theta, &d_q_d_w)) continue;
    normal += d_q_d_w.transpose() * d_q_d_w;
    right += d_q_d_w.transpose() * d_q_d_theta;
  }
  const Eigen::LDLT<Eigen::Matrix3d> ldlt(normal);
  rotation_response_ = ldlt.info() == Eigen::Success && normal.determinant() > 0 ? Eigen::MatrixXd(ldlt.solve(right))
                                                                                  : Eigen::MatrixXd::Zero(3, n);
}

bool ProjectionUncertainty::jacobians(double u, double v, Eigen::MatrixXd* d_q_d_theta, Eigen::Matrix<double, 2, 3>* d_q_d_w) const {
  const model::Intrinsics& intr = result_.intrinsics;
  Eigen::Vector3d ray;
  if (!model::unproject(intr, u, v, &ray)) return false;
  const Eigen::Vector3d p = ray * distance_m_.value_or(1.0);
  auto project = [&](const model::Intrinsics& q, const Eigen::Vector3d& point, Eigen::Vector2d* uv) {
    return model::project(q.data(), point.data(), uv->data());
  };
  const auto n = static_cast<Eigen::Index>(intrinsic_of_.size());
  d_q_d_theta->resize(2, n);
  for (Eigen::Index a = 0; a < n; ++a) {
    const int k = intrinsic_of_[static_cast<size_t>(a)];
    Eigen::Vector2d plus, minus;
    double h;
    if (k >= 0) {
      const auto i = static_cast<size_t>(k);
      h = std::max(1e-7, 1e-7 * std::abs(intr[i]));
      model::Intrinsics up = intr, down = intr;
      up[i] += h, down[i] -= h;
      if (!project(up, p, &plus) || !project(down, p, &minus)) return false;
    } else {
      // t_RC moves the table-fixed point in the camera frame by dt.
      h = 1e-6 * p.norm();
      const Eigen::Vector3d step = Eigen::Vector3d::Unit(-1 - k) * h;
      if (!project(intr, p + step, &plus) || !project(intr, p - step, &minus)) return false;
    }
    d_q_d_theta->col(a) = (plus - minus) / (2 * h);
  }
  const double h = 1e-7;
  for (int axis = 0; axis < 3; ++axis) {
    // A small rotation w about `axis` moves p by w x p.
    const Eigen::Vector3d move = Eigen::Vector3d::Unit(axis).cross(p) * h;
    Eigen::Vector2d plus, minus;
    if (!project(intr, p + move, &plus) || !project(intr, p - move, &minus)) return false;
    d_q_d_w->col(axis) = (plus - minus) / (2 * h);
  }
  return true;
}

std::optional<Eigen::Matrix2d> ProjectionUncertainty::covariance(double u, double v) const {
  Eigen::MatrixXd d_q_d_theta;
  Eigen::Matrix<double, 2, 3> d_q_d_w;
  if (!jacobians(u, v, &d_q_d_theta, &d_q_d_w)) return std::nullopt;
  const Eigen::MatrixXd j = d_q_d_theta - d_q_d_w * rotation_response_;
  return Eigen::Matrix2d(j * sigma_.covariance * j.transpose());
}

double ProjectionUncertainty::worst_direction_stdev(double u, double v) const {
  const auto c = covariance(u, v);
  if (!c) return std::nan("");
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> eigen(*c, Eigen::EigenvaluesOnly);
  return std::sqrt(std::max(0.0, eigen.eigenvalues()(1)));
}

UncertaintyGrid uncertainty_grid(const ProjectionUncertainty& p, const calib::CameraSpec& camera, int columns) {
  const int nu = std::max(2, columns);
  const int nv = std::max(2, static_cast<int>(std::lround(nu * static_cast<double>(camera.height) / camera.width)));
  UncertaintyGrid g;
  for (int i = 0; i < nu; ++i) g.u.push_back((camera.width - 1.0) * i / (nu - 1.0));
  for (int j = 0; j < nv; ++j) g.v.push_back((camera.height - 1.0) * j / (nv - 1.0));
  g.stdev_px.resize(nv, nu);
  for (int j = 0; j < nv; ++j)
    for (int i = 0; i < nu; ++i) g.stdev_px(j, i) = p.worst_direction_stdev(g.u[static_cast<size_t>(i)], g.v[static_cast<size_t>(j)]);
  return g;
}

}  // namespace goniocal::report
