#include "vision/spot_estimators.h"

#include <Eigen/Dense>
#include <cmath>
#include <vector>

namespace goniocal::vision {

CentreEstimate thresholded_centroid(const cv::Mat& window, cv::Point origin, double threshold) {
  double sum = 0.0, su = 0.0, sv = 0.0, suu = 0.0, svv = 0.0;
  for (int y = 0; y < window.rows; ++y) {
    const float* row = window.ptr<float>(y);
    for (int x = 0; x < window.cols; ++x) {
      const double w = row[x];
      if (w <= threshold) continue;
      sum += w;
      su += w * x;
      sv += w * y;
      suu += w * x * x;
      svv += w * y * y;
    }
  }
  CentreEstimate e;
  if (sum <= 0.0) {
    e.converged = false;
    return e;
  }
  const double mu = su / sum, mv = sv / sum;
  e.u = origin.x + mu;
  e.v = origin.y + mv;
  e.size = std::sqrt(std::max(0.0, (suu / sum - mu * mu + svv / sum - mv * mv) / 2.0));
  return e;
}

CentreEstimate iterative_weighted_centroid(const cv::Mat& window, cv::Point origin, CentreEstimate start) {
  CentreEstimate e = start;
  double weight_sigma = std::max(start.size, 0.7);
  e.converged = false;
  for (int iteration = 0; iteration < 60; ++iteration) {
    const double cu = e.u - origin.x, cv_ = e.v - origin.y;
    const double k = 1.0 / (2.0 * weight_sigma * weight_sigma);
    double sum = 0.0, su = 0.0, sv = 0.0, srr = 0.0;
    for (int y = 0; y < window.rows; ++y) {
      const float* row = window.ptr<float>(y);
      const double dy = y - cv_;
      for (int x = 0; x < window.cols; ++x) {
        const double dx = x - cu;
        const double w = std::exp(-(dx * dx + dy * dy) * k) * row[x];
        sum += w;
        su += w * dx;
        sv += w * dy;
        srr += w * (dx * dx + dy * dy);
      }
    }
    if (sum <= 0.0) return start;
    const double du = su / sum, dv = sv / sum;
    e.u += du;
    e.v += dv;
    // The weighted second moment of a Gaussian of sigma s under a weight of sigma w is
    // s^2 w^2 / (s^2 + w^2); invert it so the weight follows the spot's own size.
    const double m2 = srr / sum / 2.0;
    const double w2 = weight_sigma * weight_sigma;
    if (m2 > 0.0 && m2 < 0.95 * w2) e.size = std::sqrt(m2 * w2 / (w2 - m2));
    weight_sigma = std::clamp(e.size, 0.7, 3.0 * std::max(start.size, 0.7));
    if (std::abs(e.u - origin.x - cu) > window.cols || std::abs(e.v - origin.y - cv_) > window.rows) return start;
    if (du * du + dv * dv < 1e-10) {
      e.converged = true;
      break;
    }
  }
  return e;
}

namespace {

// One axis of the pixel-integrated Gaussian and its derivatives by centre and sigma.
struct AxisProfile {
  std::vector<double> value, d_centre, d_sigma;
};

AxisProfile axis_profile(int n, double centre, double sigma) {
  AxisProfile p;
  p.value.resize(n);
  p.d_centre.resize(n);
  p.d_sigma.resize(n);
  const double k = 1.0 / (std::sqrt(2.0) * sigma);
  const double inv_sqrt_pi = 1.0 / std::sqrt(M_PI);
  for (int i = 0; i < n; ++i) {
    const double a = (i + 0.5 - centre) * k, b = (i - 0.5 - centre) * k;
    const double ea = std::exp(-a * a), eb = std::exp(-b * b);
    p.value[i] = 0.5 * (std::erf(a) - std::erf(b));
    p.d_centre[i] = -inv_sqrt_pi * k * (ea - eb);
    p.d_sigma[i] = -inv_sqrt_pi / sigma * (a * ea - b * eb);
  }
  return p;
}

}  // namespace

namespace {

CentreEstimate fit_once(const cv::Mat& window, const cv::Mat& valid, cv::Point origin, CentreEstimate start,
                        double* sigma_out, double* offset_out, double* flux_out) {
  // Parameters: centre u, v (window coordinates), flux, sigma, offset.
  using Vector5 = Eigen::Matrix<double, 5, 1>;
  using Matrix5 = Eigen::Matrix<double, 5, 5>;
  double total = 0.0;
  for (int y = 0; y < window.rows; ++y)
    for (int x = 0; x < window.cols; ++x) total += window.at<float>(y, x);
  Vector5 p;
  p << start.u - origin.x, start.v - origin.y, std::max(total, 1.0), std::max(start.size, 0.5), 0.0;

  auto evaluate = [&](const Vector5& q, Matrix5* normal, Vector5* gradient) {
    const AxisProfile px = axis_profile(window.cols, q[0], q[3]);
    const AxisProfile py = axis_profile(window.rows, q[1], q[3]);
    double cost = 0.0;
    if (normal) normal->setZero();
    if (gradient) gradient->setZero();
    for (int y = 0; y < window.rows; ++y) {
      const float* row = window.ptr<float>(y);
      const std::uint8_t* ok = valid.empty() ? nullptr : valid.ptr<std::uint8_t>(y);
      for (int x = 0; x < window.cols; ++x) {
        if (ok && !ok[x]) continue;
        const double shape = px.value[x] * py.value[y];
        const double r = q[4] + q[2] * shape - row[x];
        cost += r * r;
        if (!normal) continue;
        Vector5 j;
        j << q[2] * px.d_centre[x] * py.value[y], q[2] * px.value[x] * py.d_centre[y], shape,
            q[2] * (px.d_sigma[x] * py.value[y] + px.value[x] * py.d_sigma[y]), 1.0;
        *normal += j * j.transpose();
        *gradient += j * r;
      }
    }
    return cost;
  };

  CentreEstimate e = start;
  e.converged = false;
  double lambda = 1e-3;
  Matrix5 normal;
  Vector5 gradient;
  double cost = evaluate(p, &normal, &gradient);
  for (int iteration = 0; iteration < 50; ++iteration) {
    Matrix5 damped = normal;
    damped.diagonal() *= 1.0 + lambda;
    const Vector5 step = damped.ldlt().solve(-gradient);
    if (!step.allFinite()) break;
    const Vector5 trial = p + step;
    const bool sane = trial[3] > 0.2 && trial[3] < window.cols + window.rows && trial[2] > 0.0;
    const double trial_cost = sane ? evaluate(trial, nullptr, nullptr) : INFINITY;
    if (trial_cost < cost) {
      p = trial;
      lambda = std::max(lambda / 10.0, 1e-9);
      const bool small = std::hypot(step[0], step[1]) < 1e-6;
      cost = evaluate(p, &normal, &gradient);
      if (small) {
        e.converged = true;
        break;
      }
    } else {
      lambda *= 10.0;
      if (lambda > 1e8) {
        e.converged = true;  // no further decrease possible: at the minimum to precision
        break;
      }
    }
  }
  const bool inside = p[0] >= -0.5 && p[1] >= -0.5 && p[0] <= window.cols - 0.5 && p[1] <= window.rows - 0.5;
  if (!inside) e.converged = false;
  if (!e.converged) return CentreEstimate{start.u, start.v, start.size, false};
  e.u = origin.x + p[0];
  e.v = origin.y + p[1];
  e.size = p[3];
  *sigma_out = p[3];
  *offset_out = p[4];
  *flux_out = p[2];
  return e;
}

}  // namespace

CentreEstimate gaussian_fit(const cv::Mat& window, const cv::Mat& valid, cv::Point origin, CentreEstimate start,
                            double noise) {
  double sigma = 0.0, offset = 0.0, flux = 0.0;
  CentreEstimate e = fit_once(window, valid, origin, start, &sigma, &offset, &flux);
  if (!e.converged) return e;
  // One robust pass: pixels far above the fitted model (a hot pixel or cosmic-ray hit on the
  // spot itself, which the isolation test cannot see) are left out and the fit repeated. The
  // allowance grows with the model to admit the spot's own shot noise.
  cv::Mat keep = valid.empty() ? cv::Mat(window.size(), CV_8U, cv::Scalar(1)) : valid.clone();
  const double cu = e.u - origin.x, cv_ = e.v - origin.y;
  const AxisProfile px = axis_profile(window.cols, cu, sigma), py = axis_profile(window.rows, cv_, sigma);
  int outliers = 0;
  for (int y = 0; y < window.rows; ++y)
    for (int x = 0; x < window.cols; ++x) {
      const double model = offset + flux * px.value[x] * py.value[y];
      if (window.at<float>(y, x) - model > 6.0 * noise + 0.2 * std::abs(model)) {
        keep.at<std::uint8_t>(y, x) = 0;
        ++outliers;
      }
    }
  if (outliers == 0 || outliers > 4) return e;  // many outliers: the model, not the pixels, is off
  const CentreEstimate refit = fit_once(window, keep, origin, e, &sigma, &offset, &flux);
  return refit.converged ? refit : e;
}

}  // namespace goniocal::vision
