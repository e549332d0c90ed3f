// Chessboard calibration benchmark: the Ceres bundle adjustment of goniocal's camera model
// against OpenCV's calibrateCamera on the same detected corners. Views are exact renders of an
// improved board (9x7 squares of 30 mm) through the published camera (2048x2048, a = 4562 px,
// b2 = 4.4e-5), at random tilts to ~35 degrees and rolls, blur 1 and noise 2; each trial
// detects its views, solves with both, and compares every intrinsic with the truth. Prints
// markdown tables: per parameter the RMS error over the trials, the median reported sigma and
// how many trials fall within 3 sigma; then RMS residual and solve time.
//
//   calibration_bench [--trials N] [--views N] [--seed S]
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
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
  std::vector<std::vector<double>> error, sigma;  // per parameter, per trial
  std::vector<double> rms, seconds;
  std::vector<int> held_b1, held_b2;
  int failed = 0;
  Tally() : error(model::kIntrinsicCount), sigma(model::kIntrinsicCount) {}
};

double median(std::vector<double> v) {
  if (v.empty()) return NAN;
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

}  // namespace

int main(int argc, char** argv) {
  int trials = 5, n_views = 10;
  unsigned seed = 1;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--trials" && i + 1 < argc) trials = std::atoi(argv[++i]);
    else if (a == "--views" && i + 1 < argc) n_views = std::atoi(argv[++i]);
    else if (a == "--seed" && i + 1 < argc) seed = static_cast<unsigned>(std::atoi(argv[++i]));
    else {
      std::fprintf(stderr, "usage: %s [--trials N] [--views N] [--seed S]\n", argv[0]);
      return 2;
    }
  }
  cv::setNumThreads(1);
  const model::Intrinsics truth = calib::published_intrinsics();
  const calib::CameraSpec camera = calib::published_camera();
  const ImprovedBoard board{9, 7, 30.0};
  const BoardSpec spec = parse_board_spec("improved:9x7:30");
  RenderStyle style;
  style.blur_sigma = 1.0, style.noise_sigma = 2.0, style.supersampling = 4;
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1, 1);
  const char* names[] = {"ceres (goniocal model)", "ceres, b1/b2 tried free", "opencv calibrateCamera"};
  Tally tally[3];
  int detected = 0, rendered = 0;
  for (int t = 0; t < trials; ++t) {
    std::vector<CalibrationView> views;
    for (int k = 0; k < n_views; ++k) {
      // Tilt up to ~35 degrees about a random axis, any roll, the board's centre within 70 mm of the axis.
      const double tilt = 0.25 + 0.37 * std::abs(u(rng)), axis = M_PI * u(rng), roll = M_PI * u(rng);
      cv::Matx33d r_tilt, r_roll;
      cv::Rodrigues(cv::Vec3d(tilt * std::cos(axis), tilt * std::sin(axis), 0), r_tilt);
      cv::Rodrigues(cv::Vec3d(0, 0, roll), r_roll);
      const cv::Matx33d r = r_tilt * r_roll;
      cv::Vec3d rvec;
      cv::Rodrigues(r, rvec);
      const cv::Vec3d centre(board.cols / 2.0 * board.square_mm, board.rows / 2.0 * board.square_mm, 0);
      const cv::Vec3d t_vec = cv::Vec3d(50 * u(rng), 50 * u(rng), 1250 + 60 * u(rng)) - r * centre;
      auto view = std::make_shared<ModelCameraView>(truth, rvec, t_vec, board.square_mm);
      style.seed = rng();
      const cv::Mat image = render_scene({camera.width, camera.height}, {SceneBoard{printed_shape(board), view, true}}, style);
      ++rendered;
      const Detection det = detect_board(image, spec);
      if (!det.ok) continue;
      ++detected;
      views.push_back({"t" + std::to_string(t) + "v" + std::to_string(k), image.size(), det.corners});
    }
    for (int s = 0; s < 3; ++s) {
      ZhangOptions options;
      options.solver = s == 2 ? ZhangSolver::opencv : ZhangSolver::ceres;
      options.allow_b = s == 1;
      try {
        const auto start = std::chrono::steady_clock::now();
        const ZhangCalibration cal = calibrate_zhang(views, spec, options);
        tally[s].seconds.push_back(std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
        const auto& res = cal.result;
        for (int p = 0; p < model::kIntrinsicCount; ++p) {
          const auto i = static_cast<std::size_t>(p);
          tally[s].error[i].push_back(res.intrinsics[i] - truth[i]);
          tally[s].sigma[i].push_back(res.std[i]);
        }
        tally[s].rms.push_back(std::hypot(res.rms_u_px, res.rms_v_px));
        tally[s].held_b1.push_back(std::count(res.held.begin(), res.held.end(), "b1") > 0);
        tally[s].held_b2.push_back(std::count(res.held.begin(), res.held.end(), "b2") > 0);
      } catch (const std::exception& e) {
        std::fprintf(stderr, "trial %d, %s: %s\n", t, names[s], e.what());
        tally[s].failed++;
      }
    }
  }
  std::printf("%d trials of %d views (%d of %d rendered views detected)\n\n", trials, n_views, detected, rendered);
  std::printf("| parameter | truth | solver | RMS error | median sigma | within 3 sigma |\n| --- | ---: | --- | ---: | ---: | ---: |\n");
  for (int p = 0; p < model::kIntrinsicCount; ++p) {
    const auto i = static_cast<std::size_t>(p);
    for (int s = 0; s < 3; ++s) {
      const auto& e = tally[s].error[i];
      const auto& sg = tally[s].sigma[i];
      if (e.empty()) continue;
      double sum = 0;
      int within = 0, with_sigma = 0;
      for (std::size_t k = 0; k < e.size(); ++k) {
        sum += e[k] * e[k];
        if (std::isfinite(sg[k])) ++with_sigma, within += std::abs(e[k]) <= 3 * sg[k];
      }
      std::vector<double> finite;
      for (double v : sg)
        if (std::isfinite(v)) finite.push_back(v);
      std::printf("| %s | %.6g | %s | %.4g | %s | %s |\n", std::string(model::kIntrinsicNames[i]).c_str(), truth[i], names[s],
                  std::sqrt(sum / static_cast<double>(e.size())),
                  finite.empty() ? "held" : (std::to_string(median(finite)).c_str()),
                  with_sigma == 0 ? "-" : (std::to_string(within) + "/" + std::to_string(with_sigma)).c_str());
    }
  }
  std::printf("\n| solver | solved | b1 held | b2 held | median RMS residual px | median solve ms |\n| --- | ---: | ---: | ---: | ---: | ---: |\n");
  for (int s = 0; s < 3; ++s) {
    const auto& ta = tally[s];
    std::printf("| %s | %zu/%d | %d | %d | %.4f | %.1f |\n", names[s], ta.rms.size(), trials,
                static_cast<int>(std::count(ta.held_b1.begin(), ta.held_b1.end(), 1)),
                static_cast<int>(std::count(ta.held_b2.begin(), ta.held_b2.end(), 1)), median(ta.rms),
                1000 * median(ta.seconds));
  }
  return 0;
}
