// Step 4 of the detector: sub-pixel corner positions.
//
// Förstner (paper eq. 5-6): the corner is the point closest, in the least-squares sense, to
// every gradient line of the window (sum of g g^T (x - p) = 0). It is the published method and
// OpenCV's cornerSubPix; its bias grows with blur and perspective.
//
// Edge model: the window is fitted with the image of an ideal X-junction, two straight edges
// through the corner blurred by a Gaussian: I = m + a erf(d1 / (sqrt2 b)) erf(d2 / (sqrt2 b)).
// For perpendicular edges this is exactly the blurred junction; otherwise it is point-symmetric
// about the corner like the true image, so the centre stays unbiased. The covariance of the
// fit gives each corner's uncertainty.
#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>

#include "chessboard/detect_steps.h"

namespace goniocal::chessboard {

namespace {

constexpr int kParams = 7;  // cx, cy, alpha1, alpha2, m, a, b
using Vec = cv::Vec<double, kParams>;
using Mat = cv::Matx<double, kParams, kParams>;

bool inside(const cv::Mat& img, cv::Point2d p, double margin) {
  return p.x >= margin && p.y >= margin && p.x < img.cols - 1 - margin && p.y < img.rows - 1 - margin;
}

struct Sample {
  double x, y, value, weight;
};

// `usable` (optional, CV_8U of the image's size): pixels where it is 0 are left out.
std::vector<Sample> window_samples(const cv::Mat& grey, cv::Point2d centre, double radius, const cv::Mat& usable) {
  std::vector<Sample> out;
  int r = static_cast<int>(std::ceil(radius));
  int cx = static_cast<int>(std::lround(centre.x)), cy = static_cast<int>(std::lround(centre.y));
  for (int y = cy - r; y <= cy + r; ++y) {
    for (int x = cx - r; x <= cx + r; ++x) {
      double dx = x - centre.x, dy = y - centre.y;
      // A smooth taper to zero at the rim, so that pixels entering or leaving the disc do not
      // pull the centre (the disc is not symmetric about a sub-pixel centre).
      double q = (dx * dx + dy * dy) / (radius * radius);
      if (q < 1 && (usable.empty() || usable.at<uchar>(y, x) != 0))
        out.push_back({double(x), double(y), grey.at<double>(y, x), (1 - q) * (1 - q)});
    }
  }
  return out;
}

// Residuals and (optionally) the normal equations at parameters p. The hot loop of the detector:
// the normal matrices are accumulated as upper triangles in plain arrays and mirrored once.
double evaluate(const std::vector<Sample>& samples, const Vec& p, Mat* jtj, Vec* jtr,
                Mat* jtw2j = nullptr) {
  const double c1 = std::cos(p[2]), s1 = std::sin(p[2]), c2 = std::cos(p[3]), s2 = std::sin(p[3]);
  const double b = p[6], k = 1.0 / (std::sqrt(2.0) * b), gk = 2.0 / std::sqrt(CV_PI) * k;
  double cost = 0;
  double a[kParams][kParams] = {}, a2[kParams][kParams] = {}, g[kParams] = {};
  for (const Sample& s : samples) {
    const double ux = s.x - p[0], uy = s.y - p[1];
    const double d1 = -s1 * ux + c1 * uy, d2 = -s2 * ux + c2 * uy;  // signed distances to the lines
    const double e1 = std::erf(d1 * k), e2 = std::erf(d2 * k);
    const double r = p[4] + p[5] * e1 * e2 - s.value;
    cost += s.weight * r * r;
    if (!jtj) continue;
    const double g1 = gk * std::exp(-d1 * d1 * k * k), g2 = gk * std::exp(-d2 * d2 * k * k);
    const double j[kParams] = {p[5] * (g1 * s1 * e2 + e1 * g2 * s2),
                               p[5] * (-g1 * c1 * e2 - e1 * g2 * c2),
                               p[5] * g1 * (-(c1 * ux + s1 * uy)) * e2,
                               p[5] * e1 * g2 * (-(c2 * ux + s2 * uy)),
                               1.0,
                               e1 * e2,
                               p[5] * (g1 * (-d1 / b) * e2 + e1 * g2 * (-d2 / b))};
    const double w = s.weight, wr = w * r, w2 = w * w;
    for (int i = 0; i < kParams; ++i) {
      const double wji = w * j[i];
      g[i] += wr * j[i];
      for (int m = i; m < kParams; ++m) a[i][m] += wji * j[m];
      if (jtw2j) {
        const double w2ji = w2 * j[i];
        for (int m = i; m < kParams; ++m) a2[i][m] += w2ji * j[m];
      }
    }
  }
  if (jtj) {
    for (int i = 0; i < kParams; ++i) {
      (*jtr)[i] = g[i];
      for (int m = i; m < kParams; ++m) {
        (*jtj)(i, m) = (*jtj)(m, i) = a[i][m];
        if (jtw2j) (*jtw2j)(i, m) = (*jtw2j)(m, i) = a2[i][m];
      }
    }
  }
  return cost;
}

}  // namespace

RefinedCorner refine_forstner(const cv::Mat& grey, cv::Point2d start, double radius) {
  return refine_forstner(grey, start, radius, cv::Mat());
}

RefinedCorner refine_forstner(const cv::Mat& grey, cv::Point2d start, double radius, const cv::Mat& usable) {
  RefinedCorner out;
  cv::Point2d p = start;
  int r = static_cast<int>(std::ceil(radius));
  for (int iteration = 0; iteration < 20; ++iteration) {
    if (!inside(grey, p, r + 2)) return out;
    int cx = static_cast<int>(std::lround(p.x)), cy = static_cast<int>(std::lround(p.y));
    double a = 0, b = 0, c = 0, e = 0, f = 0;
    const double sigma2 = radius * radius / 4;
    for (int y = cy - r; y <= cy + r; ++y) {
      for (int x = cx - r; x <= cx + r; ++x) {
        double dx = x - p.x, dy = y - p.y;
        if (dx * dx + dy * dy > radius * radius) continue;
        if (!usable.empty() && usable.at<uchar>(y, x) == 0) continue;
        double w = std::exp(-(dx * dx + dy * dy) / (2 * sigma2));
        double ix = (grey.at<double>(y, x + 1) - grey.at<double>(y, x - 1)) / 2;
        double iy = (grey.at<double>(y + 1, x) - grey.at<double>(y - 1, x)) / 2;
        a += w * ix * ix, b += w * ix * iy, c += w * iy * iy;
        e += w * (ix * ix * x + ix * iy * y);
        f += w * (iy * iy * y + ix * iy * x);
      }
    }
    double d = a * c - b * b;
    if (!(std::abs(d) > 1e-12)) return out;
    cv::Point2d next((c * e - b * f) / d, (a * f - b * e) / d);
    double step = cv::norm(next - p);
    p = next;
    if (cv::norm(p - start) > radius) return out;
    if (step < 1e-3) break;
  }
  out.ok = true;
  out.position = p;
  return out;
}

RefinedCorner refine_edge_model(const cv::Mat& grey, cv::Point2d start, cv::Point2d dir1,
                                cv::Point2d dir2, double radius) {
  return refine_edge_model(grey, start, dir1, dir2, radius, cv::Mat());
}

RefinedCorner refine_edge_model(const cv::Mat& grey, cv::Point2d start, cv::Point2d dir1, cv::Point2d dir2,
                                double radius, const cv::Mat& usable) {
  RefinedCorner out;
  Vec p;
  p[0] = start.x, p[1] = start.y;
  p[2] = std::atan2(dir1.y, dir1.x), p[3] = std::atan2(dir2.y, dir2.x);
  p[6] = std::max(0.7, radius / 8);

  constexpr int kPasses = 2;  // the second pass re-centres the window on the first's result
  for (int pass = 0; pass < kPasses; ++pass) {
    cv::Point2d centre(p[0], p[1]);
    if (!inside(grey, centre, radius + 2)) return out;
    std::vector<Sample> samples = window_samples(grey, centre, radius, usable);
    if (samples.size() < 3 * kParams) return out;
    if (pass == 0) {
      // Linear start for the mean and the amplitude (its sign is the junction's polarity).
      double k = 1.0 / (std::sqrt(2.0) * p[6]);
      double n = 0, se = 0, see = 0, sv = 0, sev = 0;
      for (const Sample& s : samples) {
        double ux = s.x - p[0], uy = s.y - p[1];
        double e = std::erf((-std::sin(p[2]) * ux + std::cos(p[2]) * uy) * k) *
                   std::erf((-std::sin(p[3]) * ux + std::cos(p[3]) * uy) * k);
        n += 1, se += e, see += e * e, sv += s.value, sev += e * s.value;
      }
      double det = n * see - se * se;
      if (!(std::abs(det) > 1e-9)) return out;
      p[5] = (n * sev - se * sv) / det;
      p[4] = (sv - p[5] * se) / n;
    }
    // Levenberg-Marquardt on the fixed sample set.
    double lambda = 1e-3;
    Mat jtj;
    Vec jtr;
    double cost = evaluate(samples, p, &jtj, &jtr);
    for (int it = 0; it < 30; ++it) {
      Mat damped = jtj;
      for (int i = 0; i < kParams; ++i) damped(i, i) += lambda * (jtj(i, i) + 1e-9);
      Vec step;
      if (!cv::solve(damped, -jtr, step, cv::DECOMP_CHOLESKY)) return out;
      Vec trial = p + step;
      trial[6] = std::clamp(trial[6], 0.3, radius);
      Mat trial_jtj;
      Vec trial_jtr;
      const double trial_cost = evaluate(samples, trial, nullptr, nullptr);  // the normal equations only if taken
      if (trial_cost < cost) {
        evaluate(samples, trial, &trial_jtj, &trial_jtr);
        bool small = std::hypot(step[0], step[1]) < 1e-4 || cost - trial_cost < 1e-8 * cost;
        p = trial, cost = trial_cost, jtj = trial_jtj, jtr = trial_jtr;
        lambda = std::max(lambda / 10, 1e-9);
        if (small) break;
      } else {
        lambda *= 10;
        if (lambda > 1e8) break;
      }
    }
    if (pass == kPasses - 1) {
      // Uncertainty of the weighted fit (sandwich form): the pixel noise variance estimated
      // from the weighted residuals, times (J'WJ)^-1 J'W^2J (J'WJ)^-1.
      Mat inv, jtw2j;
      Vec unused_jtr;
      evaluate(samples, p, &jtj, &unused_jtr, &jtw2j);
      if (!cv::invert(jtj, inv, cv::DECOMP_CHOLESKY)) return out;
      double weight_sum = 0;
      for (const Sample& sm : samples) weight_sum += sm.weight;
      const double n = static_cast<double>(samples.size());
      double var = cost / weight_sum * n / (n - kParams);
      Mat cov = inv * jtw2j * inv * var;
      out.sigma = std::sqrt(std::max(0.0, (cov(0, 0) + cov(1, 1)) / 2));
    }
  }
  out.position = {p[0], p[1]};
  out.contrast = p[5];
  out.blur = p[6];
  double lines_sine = std::abs(std::sin(p[2] - p[3]));
  out.ok = std::isfinite(out.position.x) && std::isfinite(out.position.y) &&
           cv::norm(out.position - start) < radius / 2 && lines_sine > 0.25 &&
           std::abs(p[5]) > 3.0 && p[6] < radius / 2;
  return out;
}

}  // namespace goniocal::chessboard
