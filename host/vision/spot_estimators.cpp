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

// Pixel i spans the edges i - 0.5 and i + 0.5; each edge's erf and exp is computed once and
// shared by the two pixels beside it ((i + 1) - 0.5 is i + 0.5 exactly).
void axis_profile(int n, double centre, double sigma, AxisProfile& p) {
  p.value.resize(std::size_t(n));
  p.d_centre.resize(std::size_t(n));
  p.d_sigma.resize(std::size_t(n));
  const double k = 1.0 / (std::sqrt(2.0) * sigma);
  const double inv_sqrt_pi = 1.0 / std::sqrt(M_PI);
  double b = (0 - 0.5 - centre) * k, eb = std::exp(-b * b), erf_b = std::erf(b);
  for (int i = 0; i < n; ++i) {
    const double a = (i + 0.5 - centre) * k;
    const double ea = std::exp(-a * a), erf_a = std::erf(a);
    p.value[std::size_t(i)] = 0.5 * (erf_a - erf_b);
    p.d_centre[std::size_t(i)] = -inv_sqrt_pi * k * (ea - eb);
    p.d_sigma[std::size_t(i)] = -inv_sqrt_pi / sigma * (a * ea - b * eb);
    b = a;
    eb = ea;
    erf_b = erf_a;
  }
}

AxisProfile axis_profile(int n, double centre, double sigma) {
  AxisProfile p;
  axis_profile(n, centre, sigma, p);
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

  AxisProfile px, py;
  // Cost, normal matrix J^T J and gradient J^T r at q. The model is separable, flux x
  // value_x(u) x value_y(v) + offset, so every entry of J^T J over the whole window is a product
  // of sums along x and along y; the pixels left out (`valid` zero) are taken off again one by
  // one. The residuals, and from them the cost and J^T r, are summed pixel by pixel (J^T r
  // through each row's sums of r weighted by the x profiles).
  auto evaluate = [&](const Vector5& q, Matrix5& normal, Vector5& gradient) {
    axis_profile(window.cols, q[0], q[3], px);
    axis_profile(window.rows, q[1], q[3], py);
    const double f = q[2];
    double cost = 0.0;
    double g[5] = {};
    double out[5][5] = {};  // sum of j j^T over the pixels left out, upper triangle
    for (int y = 0; y < window.rows; ++y) {
      const float* row = window.ptr<float>(y);
      const std::uint8_t* ok = valid.empty() ? nullptr : valid.ptr<std::uint8_t>(y);
      const double vy = py.value[std::size_t(y)], cy = py.d_centre[std::size_t(y)], sy = py.d_sigma[std::size_t(y)];
      double rv = 0.0, rc = 0.0, rs = 0.0, r1 = 0.0;
      for (int x = 0; x < window.cols; ++x) {
        const std::size_t i = std::size_t(x);
        if (ok && !ok[x]) {
          const double j[5] = {f * px.d_centre[i] * vy, f * px.value[i] * cy, px.value[i] * vy,
                               f * (px.d_sigma[i] * vy + px.value[i] * sy), 1.0};
          for (int a = 0; a < 5; ++a)
            for (int b = a; b < 5; ++b) out[a][b] += j[a] * j[b];
          continue;
        }
        const double shape = px.value[i] * vy;
        const double r = q[4] + f * shape - row[x];
        cost += r * r;
        rv += px.value[i] * r;
        rc += px.d_centre[i] * r;
        rs += px.d_sigma[i] * r;
        r1 += r;
      }
      g[0] += vy * rc;
      g[1] += cy * rv;
      g[2] += vy * rv;
      g[3] += vy * rs + sy * rv;
      g[4] += r1;
    }
    gradient << f * g[0], f * g[1], g[2], f * g[3], g[4];
    struct Sums {
      double vv = 0, cc = 0, ss = 0, cv = 0, cs = 0, vs = 0, v = 0, c = 0, s = 0;
    };
    auto sums = [](const AxisProfile& a) {
      Sums t;
      for (std::size_t i = 0; i < a.value.size(); ++i) {
        const double v = a.value[i], c = a.d_centre[i], s = a.d_sigma[i];
        t.vv += v * v, t.cc += c * c, t.ss += s * s, t.cv += c * v, t.cs += c * s, t.vs += v * s;
        t.v += v, t.c += c, t.s += s;
      }
      return t;
    };
    const Sums X = sums(px), Y = sums(py);
    const double ff = f * f;
    double n[5][5];
    n[0][0] = ff * X.cc * Y.vv;
    n[0][1] = ff * X.cv * Y.cv;
    n[0][2] = f * X.cv * Y.vv;
    n[0][3] = ff * (X.cs * Y.vv + X.cv * Y.vs);
    n[0][4] = f * X.c * Y.v;
    n[1][1] = ff * X.vv * Y.cc;
    n[1][2] = f * X.vv * Y.cv;
    n[1][3] = ff * (X.vs * Y.cv + X.vv * Y.cs);
    n[1][4] = f * X.v * Y.c;
    n[2][2] = X.vv * Y.vv;
    n[2][3] = f * (X.vs * Y.vv + X.vv * Y.vs);
    n[2][4] = X.v * Y.v;
    n[3][3] = ff * (X.ss * Y.vv + 2.0 * X.vs * Y.vs + X.vv * Y.ss);
    n[3][4] = f * (X.s * Y.v + X.v * Y.s);
    n[4][4] = double(window.cols) * window.rows;
    for (int a = 0; a < 5; ++a)
      for (int b = a; b < 5; ++b) normal(a, b) = normal(b, a) = n[a][b] - out[a][b];
    return cost;
  };

  CentreEstimate e = start;
  e.converged = false;
  double lambda = 1e-3;
  Matrix5 normal;
  Vector5 gradient;
  double cost = evaluate(p, normal, gradient);
  for (int iteration = 0; iteration < 50; ++iteration) {
    Matrix5 damped = normal;
    damped.diagonal() *= 1.0 + lambda;
    const Vector5 step = damped.ldlt().solve(-gradient);
    if (!step.allFinite()) break;
    const Vector5 trial = p + step;
    const bool sane = trial[3] > 0.2 && trial[3] < window.cols + window.rows && trial[2] > 0.0;
    // The trial's normal equations come with its cost (one pass over the window): kept if it is
    // accepted, which is most steps.
    Matrix5 trial_normal;
    Vector5 trial_gradient;
    const double trial_cost = sane ? evaluate(trial, trial_normal, trial_gradient) : INFINITY;
    if (trial_cost < cost) {
      p = trial;
      lambda = std::max(lambda / 10.0, 1e-9);
      const bool small = std::hypot(step[0], step[1]) < 1e-6;
      cost = trial_cost;
      normal = trial_normal;
      gradient = trial_gradient;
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
