// Chessboard calibration benchmark: the Ceres bundle adjustment of goniocal's camera model
// against OpenCV's calibrateCamera on the same corners, and whether the sigmas each reports are
// honest. Views are exact renders of an improved board (9x7 squares of 30 mm) through the
// published camera (2048x2048, a = 4562 px, b2 = 4.4e-5), at random tilts to ~35 degrees and
// rolls, blur 1 and noise 2; each trial detects its views, solves with every solver, and compares
// every intrinsic with the truth.
//
// Besides the detected corners, every trial also solves two controls on the same views: the true
// corners plus i.i.d. Gaussian noise of the detector's measured RMS error ("truth + iid"), and the
// true corners plus the detector's own errors shuffled across the trial's corners with random
// signs ("truth + shuffled": the same error distribution, without its spatial structure). It
// prints the detector's errors (detected - truth): RMS, the per-view mean, and the correlation
// of neighbouring corners' errors.
//
// --noise-only SIGMA skips the renders: the true corners of every view plus i.i.d. Gaussian noise
// of SIGMA px (the covariance's own assumption; fast enough for hundreds of trials).
//
// Prints markdown tables: per parameter and solver the RMS error over the trials, the median
// reported sigma (and the covariance's and the jackknife's where they differ), and the RMS of
// error / sigma over trials (1 for an honest sigma) with its 1-sigma sampling range; then the
// RMS residual and solve time.
//
//   calibration_bench [--trials N] [--views N] [--seed S] [--noise-only SIGMA]
//                     [--supersampling N] [--blur SIGMA] [--noise GREY] [--trace]
// --trace: one line per trial and solver on stderr (error / covariance sigma, error / std).
#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <memory>
#include <opencv2/calib3d.hpp>
#include <opencv2/core/utility.hpp>
#include <random>
#include <string>
#include <vector>

#include "calib/simulate.h"
#include "chessboard/calibrate.h"
#include "chessboard/render.h"

using namespace goniocal;
using namespace goniocal::chessboard;

namespace {

struct Tally {
  std::string name;
  std::vector<std::vector<double>> error, sigma, sigma_cov, sigma_jack;  // per parameter, per trial
  std::vector<double> rms, seconds;
  std::vector<int> held_b1, held_b2;
  int failed = 0;
  explicit Tally(std::string n)
      : name(std::move(n)),
        error(model::kIntrinsicCount),
        sigma(model::kIntrinsicCount),
        sigma_cov(model::kIntrinsicCount),
        sigma_jack(model::kIntrinsicCount) {}
};

double median(std::vector<double> v) {
  std::erase_if(v, [](double x) { return !std::isfinite(x); });
  if (v.empty()) return NAN;
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

// RMS of error / sigma over the trials where sigma is finite, and how many.
std::pair<double, int> z_rms(const std::vector<double>& error, const std::vector<double>& sigma) {
  double sum = 0;
  int n = 0;
  for (std::size_t k = 0; k < error.size(); ++k) {
    if (!std::isfinite(sigma[k]) || !(sigma[k] > 0)) continue;
    sum += std::pow(error[k] / sigma[k], 2);
    ++n;
  }
  return {n ? std::sqrt(sum / n) : NAN, n};
}

std::string number(double v) {
  if (!std::isfinite(v)) return "-";
  char text[40];
  std::snprintf(text, sizeof text, "%.4g", v);
  return text;
}

void solve(Tally& tally, const std::vector<CalibrationView>& views, const BoardSpec& spec, const ZhangOptions& options,
           const model::Intrinsics& truth, int trial, bool trace) {
  try {
    const auto start = std::chrono::steady_clock::now();
    const ZhangCalibration cal = calibrate_zhang(views, spec, options);
    tally.seconds.push_back(std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
    const auto& res = cal.result;
    for (std::size_t i = 0; i < static_cast<std::size_t>(model::kIntrinsicCount); ++i) {
      tally.error[i].push_back(res.intrinsics[i] - truth[i]);
      tally.sigma[i].push_back(res.std[i]);
      tally.sigma_cov[i].push_back(res.std_covariance ? (*res.std_covariance)[i] : NAN);
      tally.sigma_jack[i].push_back(res.std_jackknife ? (*res.std_jackknife)[i] : NAN);
    }
    if (trace) {  // one line per trial and solver on stderr: error / covariance sigma, error / std
      std::fprintf(stderr, "trial %d %s:", trial, tally.name.c_str());
      for (int p : {model::ax, model::ay, model::u0, model::v0, model::k1}) {
        const auto i = static_cast<std::size_t>(p);
        std::fprintf(stderr, " %s %.3f/%.3f", std::string(model::kIntrinsicNames[i]).c_str(),
                     (res.intrinsics[i] - truth[i]) / (res.std_covariance ? (*res.std_covariance)[i] : NAN),
                     (res.intrinsics[i] - truth[i]) / res.std[i]);
      }
      std::fprintf(stderr, "\n");
    }
    tally.rms.push_back(std::hypot(res.rms_u_px, res.rms_v_px));
    tally.held_b1.push_back(std::count(res.held.begin(), res.held.end(), "b1") > 0);
    tally.held_b2.push_back(std::count(res.held.begin(), res.held.end(), "b2") > 0);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "trial %d, %s: %s\n", trial, tally.name.c_str(), e.what());
    tally.failed++;
  }
}

// Detector errors (detected - truth) pooled over views.
struct ErrorStats {
  double sum2 = 0;
  std::size_t n = 0;
  double mean2 = 0;  // sum over views of |view mean error|^2
  std::size_t views = 0, corners_in_views = 0;
  double pair_sum = 0, pair_sq = 0;  // neighbouring corners, same coordinate
  std::size_t pairs = 0;
  // The error along the radius from the principal point (positive outwards), by radius.
  static constexpr double kBinPx = 300;
  std::array<double, 5> radial_sum{}, tangential_sum{};
  std::array<std::size_t, 5> in_bin{};
};

}  // namespace

int main(int argc, char** argv) {
  int trials = 5, n_views = 10, supersampling = 4;
  unsigned seed = 1;
  double noise_only = 0, blur = 1.0, grey_noise = 2.0;
  bool trace = false;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--trials" && i + 1 < argc) trials = std::atoi(argv[++i]);
    else if (a == "--views" && i + 1 < argc) n_views = std::atoi(argv[++i]);
    else if (a == "--seed" && i + 1 < argc) seed = static_cast<unsigned>(std::atoi(argv[++i]));
    else if (a == "--noise-only" && i + 1 < argc) noise_only = std::atof(argv[++i]);
    else if (a == "--supersampling" && i + 1 < argc) supersampling = std::atoi(argv[++i]);
    else if (a == "--blur" && i + 1 < argc) blur = std::atof(argv[++i]);
    else if (a == "--noise" && i + 1 < argc) grey_noise = std::atof(argv[++i]);
    else if (a == "--trace") trace = true;
    else {
      std::fprintf(stderr,
                   "usage: %s [--trials N] [--views N] [--seed S] [--noise-only SIGMA_PX] [--supersampling N] "
                   "[--blur SIGMA_PX] [--noise GREY] [--trace]\n",
                   argv[0]);
      return 2;
    }
  }
  if (trials < 1 || n_views < 3 || noise_only < 0 || supersampling < 1) {
    std::fprintf(stderr, "%s: --trials >= 1, --views >= 3, --noise-only >= 0, --supersampling >= 1\n", argv[0]);
    return 2;
  }
  cv::setNumThreads(1);
  const model::Intrinsics truth = calib::published_intrinsics();
  const calib::CameraSpec camera = calib::published_camera();
  const ImprovedBoard board{9, 7, 30.0};
  const BoardSpec spec = parse_board_spec("improved:9x7:30");
  RenderStyle style;
  style.blur_sigma = blur, style.noise_sigma = grey_noise, style.supersampling = supersampling;
  std::mt19937 rng(seed);  // the views (the same with and without the controls)
  std::mt19937 noise_rng(seed + 7919);  // the controls' and --noise-only's noise
  std::uniform_real_distribution<double> u(-1, 1);
  std::normal_distribution<double> gauss(0, 1);
  const bool render = noise_only == 0;
  std::vector<Tally> tally;
  ZhangOptions ceres_opt, held_b, free_b, opencv_opt;
  held_b.free_b2 = false;
  free_b.allow_b = true;
  opencv_opt.solver = ZhangSolver::opencv;
  enum { kCeres, kHeldB, kFreeB, kOpenCv, kIid, kShuffled };
  tally.emplace_back(render ? "ceres (default: b2 tried free)" : "ceres, truth + iid noise");
  tally.emplace_back("ceres, b1 and b2 held");
  tally.emplace_back("ceres, b1/b2 tried free");
  tally.emplace_back(render ? "opencv calibrateCamera" : "opencv, truth + iid noise");
  if (render) tally.emplace_back("ceres, truth + iid (detector RMS)"), tally.emplace_back("ceres, truth + shuffled errors");
  ErrorStats es;
  int detected = 0, rendered = 0;
  const auto bench_start = std::chrono::steady_clock::now();
  for (int t = 0; t < trials; ++t) {
    std::vector<CalibrationView> views;
    std::vector<std::vector<cv::Point2d>> true_px;  // per view, per corner (the detected corners' ids)
    for (int k = 0; k < n_views; ++k) {
      const auto view = random_calibration_view(truth, board, rng);
      style.seed = rng();
      std::vector<DetectedCorner> corners;
      if (render) {
        const cv::Mat image =
            render_scene({camera.width, camera.height}, {SceneBoard{printed_shape(board), view, true}}, style);
        ++rendered;
        const Detection det = detect_board(image, spec);
        if (!det.ok) continue;
        ++detected;
        corners = det.corners;
      } else {
        for (int id = 0; id < board.corner_count(); ++id) corners.push_back({id, {}, 0});
      }
      std::vector<cv::Point2d> truth_px;
      for (DetectedCorner& c : corners) {
        cv::Point2d p;
        if (!view->board_to_pixel(spec.corner(c.id), p)) p = {NAN, NAN};
        truth_px.push_back(p);
        if (!render) c.position = p + cv::Point2d(noise_only * gauss(noise_rng), noise_only * gauss(noise_rng));
      }
      views.push_back({"t" + std::to_string(t) + "v" + std::to_string(k), {camera.width, camera.height}, corners});
      true_px.push_back(truth_px);
    }
    solve(tally[kCeres], views, spec, ceres_opt, truth, t, trace);
    solve(tally[kHeldB], views, spec, held_b, truth, t, trace);
    solve(tally[kFreeB], views, spec, free_b, truth, t, trace);
    solve(tally[kOpenCv], views, spec, opencv_opt, truth, t, trace);
    if (!render) continue;

    // The detector's errors in this trial, their statistics, and the two controls.
    std::vector<cv::Point2d> errors;
    for (std::size_t v = 0; v < views.size(); ++v) {
      cv::Point2d mean(0, 0);
      std::map<int, cv::Point2d> by_id;
      for (std::size_t c = 0; c < views[v].corners.size(); ++c) {
        const cv::Point2d e = views[v].corners[c].position - true_px[v][c];
        errors.push_back(e);
        by_id[views[v].corners[c].id] = e;
        const cv::Point2d d = true_px[v][c] - cv::Point2d(truth[model::u0], truth[model::v0]);
        const double radius = std::hypot(d.x, d.y);
        const auto bin = std::min<std::size_t>(es.in_bin.size() - 1, static_cast<std::size_t>(radius / ErrorStats::kBinPx));
        if (radius > 0) {
          es.radial_sum[bin] += e.dot(d) / radius, es.tangential_sum[bin] += (e.y * d.x - e.x * d.y) / radius;
          es.in_bin[bin] += 1;
        }
        es.sum2 += e.dot(e), es.n += 1, mean += e;
      }
      const double n = static_cast<double>(views[v].corners.size());
      mean *= 1.0 / n;
      es.mean2 += mean.dot(mean), es.views += 1, es.corners_in_views += views[v].corners.size();
      for (const auto& [id, e] : by_id) {
        for (int next : {id + 1, id + board.inner_rows()}) {
          if (next == id + 1 && (id + 1) % board.inner_rows() == 0) continue;  // the short line ends
          const auto it = by_id.find(next);
          if (it == by_id.end()) continue;
          es.pair_sum += e.x * it->second.x + e.y * it->second.y, es.pairs += 2;
        }
      }
    }
    double rms = 0;
    for (const cv::Point2d& e : errors) rms += e.dot(e);
    rms = std::sqrt(rms / (2.0 * static_cast<double>(errors.size())));  // per coordinate
    std::vector<CalibrationView> iid = views, shuffled = views;
    std::vector<std::size_t> order(errors.size());
    for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
    std::shuffle(order.begin(), order.end(), noise_rng);
    std::size_t next = 0;
    for (std::size_t v = 0; v < views.size(); ++v) {
      for (std::size_t c = 0; c < views[v].corners.size(); ++c) {
        iid[v].corners[c].position = true_px[v][c] + cv::Point2d(rms * gauss(noise_rng), rms * gauss(noise_rng));
        const cv::Point2d e = errors[order[next++]];
        shuffled[v].corners[c].position = true_px[v][c] + cv::Point2d(u(noise_rng) < 0 ? -e.x : e.x, u(noise_rng) < 0 ? -e.y : e.y);
      }
    }
    solve(tally[kIid], iid, spec, ceres_opt, truth, t, trace);
    solve(tally[kShuffled], shuffled, spec, ceres_opt, truth, t, trace);
  }
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - bench_start).count();
  if (render) {
    std::printf("%d trials of %d views (%d of %d rendered views detected; supersampling %d, blur %.2f px, noise %.2f grey), %.0f s\n\n",
                trials, n_views, detected, rendered, supersampling, blur, grey_noise, seconds);
    const double per_coord = std::sqrt(es.sum2 / (2.0 * static_cast<double>(es.n)));
    const double mean_rms = std::sqrt(es.mean2 / (2.0 * static_cast<double>(es.views)));
    const double corners_per_view = static_cast<double>(es.corners_in_views) / static_cast<double>(es.views);
    std::printf("Detector errors (detected - truth), %zu corners: RMS %.4f px per coordinate; RMS of the per-view mean "
                "%.4f px (%.4f if independent); correlation of neighbouring corners' errors %.3f\n",
                es.n, per_coord, mean_rms, per_coord / std::sqrt(corners_per_view),
                es.pair_sum / static_cast<double>(es.pairs) / (per_coord * per_coord));
    std::printf("Mean detector error along the radius from the principal point (outwards +) / across it, by radius:");
    for (std::size_t b = 0; b < es.in_bin.size(); ++b) {
      if (es.in_bin[b] == 0) continue;
      const double n = static_cast<double>(es.in_bin[b]);
      std::printf(" %s%.0f px: %+.4f / %+.4f (+- %.4f, %zu)", b + 1 == es.in_bin.size() ? ">" : "<",
                  (static_cast<double>(b) + (b + 1 == es.in_bin.size() ? 0 : 1)) * ErrorStats::kBinPx, es.radial_sum[b] / n,
                  es.tangential_sum[b] / n, per_coord / std::sqrt(n), es.in_bin[b]);
    }
    std::printf("\n\n");
  } else {
    std::printf("%d trials of %d views, true corners + iid Gaussian noise %.4g px per coordinate (no renders), %.0f s\n\n",
                trials, n_views, noise_only, seconds);
  }
  std::printf("| parameter | truth | solver | RMS error | median sigma | median covariance sigma | median jackknife sigma | "
              "RMS error/sigma | RMS error/covariance sigma | RMS error/jackknife sigma | within 3 sigma |\n"
              "| --- | ---: | --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: |\n");
  for (int p = 0; p < model::kIntrinsicCount; ++p) {
    const auto i = static_cast<std::size_t>(p);
    for (const Tally& ta : tally) {
      const auto& e = ta.error[i];
      if (e.empty()) continue;
      double sum = 0;
      int within = 0, with_sigma = 0;
      for (std::size_t k = 0; k < e.size(); ++k) {
        sum += e[k] * e[k];
        if (std::isfinite(ta.sigma[i][k])) ++with_sigma, within += std::abs(e[k]) <= 3 * ta.sigma[i][k];
      }
      if (with_sigma == 0 && std::sqrt(sum) == 0) continue;  // held throughout
      auto z = [&](const std::vector<double>& s) {
        const auto [value, n] = z_rms(e, s);
        if (n == 0) return std::string("-");
        // The RMS of n standard normals scatters by about 1/sqrt(2n) relative.
        return number(value) + " +- " + number(value / std::sqrt(2.0 * n));
      };
      std::printf("| %s | %.6g | %s | %s | %s | %s | %s | %s | %s | %s | %s |\n", std::string(model::kIntrinsicNames[i]).c_str(),
                  truth[i], ta.name.c_str(), number(std::sqrt(sum / static_cast<double>(e.size()))).c_str(),
                  with_sigma == 0 ? "held" : number(median(ta.sigma[i])).c_str(), number(median(ta.sigma_cov[i])).c_str(),
                  number(median(ta.sigma_jack[i])).c_str(), z(ta.sigma[i]).c_str(), z(ta.sigma_cov[i]).c_str(),
                  z(ta.sigma_jack[i]).c_str(),
                  with_sigma == 0 ? "-" : (std::to_string(within) + "/" + std::to_string(with_sigma)).c_str());
    }
  }
  std::printf("\n| solver | solved | b1 held | b2 held | median RMS residual px | median solve ms |\n| --- | ---: | ---: | ---: | ---: | ---: |\n");
  for (const Tally& ta : tally) {
    std::printf("| %s | %zu/%d | %d | %d | %.4f | %.1f |\n", ta.name.c_str(), ta.rms.size(), trials,
                static_cast<int>(std::count(ta.held_b1.begin(), ta.held_b1.end(), 1)),
                static_cast<int>(std::count(ta.held_b2.begin(), ta.held_b2.end(), 1)), median(ta.rms),
                1000 * median(ta.seconds));
  }
  return 0;
}
