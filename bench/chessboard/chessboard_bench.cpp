// Chessboard detection benchmark: exact renders (polygon-clipped area sampling) of the improved
// board and of a plain board of the same squares under the same homographies, over in-plane
// rotations 0..360, tilts to 60 degrees, blur, noise, low contrast, vignetting, clutter and
// frames with no board. Detectors: goniocal (edge-model and Förstner refinement), OpenCV
// findChessboardCorners + cornerSubPix, findChessboardCornersSB (plain and
// EXHAUSTIVE|ACCURACY), and mrgingham (its CLI, on a plain 5x5 board: it takes square grids
// only). Then ChArUco boards (clean, noise, blur + noise, partly hidden): goniocal's ChArUco
// detector (OpenCV's markers and interpolated corners, refined by edge model or Förstner) against
// OpenCV's own (detectMarkers + interpolateCornersCharuco, whose corners come from cornerSubPix).
// Everything single-threaded. Prints one markdown table per board kind.
//
//   chessboard_bench [--images N] [--size PX] [--skip-slow] [--mrgingham PATH] [--keep DIR]
//                    [--charuco-only]
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <functional>
#include <map>
#include <memory>
#include <opencv2/aruco/charuco.hpp>
#include <opencv2/calib3d.hpp>
#include <opencv2/core/utility.hpp>
#include <opencv2/imgproc.hpp>
#include <random>
#include <string>
#include <vector>
#include <sys/wait.h>
#include <unistd.h>

#include "chessboard/detect.h"
#include "chessboard/render.h"
#include "imageio/image_codec.h"

using namespace goniocal::chessboard;

namespace {

struct Condition {
  std::string name;
  RenderStyle style;
  bool board = true;
  int clutter = 0;
  double max_tilt = 60;
};

struct Stats {
  int frames = 0, detected = 0, order_ok = 0, false_positive = 0;
  std::vector<double> errors;  // per corner, pixels
  std::vector<double> millis;
};

double percentile(std::vector<double> v, double p) {
  if (v.empty()) return NAN;
  std::sort(v.begin(), v.end());
  const double last = static_cast<double>(v.size() - 1);
  return v[static_cast<std::size_t>(std::min(last, std::floor(p * last + 0.5)))];
}

struct Frame {
  cv::Mat improved, plain, plain_square;  // the three renders of one pose
  std::vector<cv::Point2d> truth_improved, truth_plain, truth_square;
  bool has_board = true;
};

// Order-agnostic accuracy (each detected point against the nearest true corner), and whether
// the ids match the printed order exactly.
void score(Stats& st, const std::vector<cv::Point2d>& found, const std::vector<int>& ids,
           const std::vector<cv::Point2d>& truth, bool has_board, double ms) {
  st.frames++;
  st.millis.push_back(ms);
  if (found.empty()) return;
  if (!has_board) {
    st.false_positive++;
    return;
  }
  st.detected++;
  bool order = found.size() == truth.size();
  for (std::size_t i = 0; i < found.size(); ++i) {
    double best = 1e9;
    std::size_t best_j = 0;
    for (std::size_t j = 0; j < truth.size(); ++j) {
      double d = cv::norm(found[i] - truth[j]);
      if (d < best) best = d, best_j = j;
    }
    st.errors.push_back(best);
    int id = ids.empty() ? static_cast<int>(i) : ids[i];
    order &= static_cast<int>(best_j) == id;
  }
  st.order_ok += order;
}

double elapsed_ms(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

SceneBoard clutter_board(std::mt19937& rng, cv::Size size) {
  static const PlainBoard texture{7, 5, 0};
  std::uniform_real_distribution<double> u(0, 1);
  cv::Point2d centre(u(rng) * size.width, u(rng) * size.height);
  cv::Matx33d h = make_board_homography({0, 0, 8, 6}, centre, 30 + 40 * u(rng), 360 * u(rng), 50 * u(rng), 360 * u(rng));
  return {printed_shape(texture), std::make_shared<HomographyView>(h), false};
}

// Runs `detect` in a child process so that a detector that does not return (OpenCV's classic
// detector can search a cluttered frame for minutes) is stopped after `seconds`.
// Returns false on timeout; the corners come back through a pipe.
bool run_with_timeout(const std::function<bool(std::vector<cv::Point2f>&)>& detect, double seconds,
                      std::vector<cv::Point2f>& corners, bool& timed_out) {
  int fd[2];
  if (pipe(fd) != 0) return false;
  pid_t pid = fork();
  if (pid == 0) {
    close(fd[0]);
    std::vector<cv::Point2f> found;
    bool ok = detect(found);
    int n = ok ? static_cast<int>(found.size()) : 0;
    if (write(fd[1], &n, sizeof n) < 0) _exit(1);
    if (n > 0 && write(fd[1], found.data(), sizeof(cv::Point2f) * found.size()) < 0) _exit(1);
    _exit(0);
  }
  close(fd[1]);
  auto t0 = std::chrono::steady_clock::now();
  timed_out = false;
  int status = 0;
  while (waitpid(pid, &status, WNOHANG) == 0) {
    if (elapsed_ms(t0) > seconds * 1000) {
      kill(pid, SIGKILL);
      waitpid(pid, &status, 0);
      timed_out = true;
      close(fd[0]);
      return false;
    }
    usleep(2000);
  }
  int n = 0;
  bool ok = read(fd[0], &n, sizeof n) == sizeof n && n > 0;
  if (ok) {
    corners.resize(static_cast<std::size_t>(n));
    ok = read(fd[0], corners.data(), sizeof(cv::Point2f) * corners.size()) ==
         static_cast<ssize_t>(sizeof(cv::Point2f) * corners.size());
  }
  close(fd[0]);
  return ok;
}

// --- ChArUco -----------------------------------------------------------------------------------

struct CharucoStats {
  int frames = 0, detected = 0, found = 0, visible = 0, wrong_ids = 0;
  int refined = -1;  // goniocal: corners its refinement placed (the others keep OpenCV's)
  std::vector<double> errors;  // per corner with the right id, pixels
  std::vector<double> millis;
};

// Every found corner is scored against the true corner of its own id; one farther than 2 px from
// it (or with an id the board does not have) counts as a wrong id.
void score_charuco(CharucoStats& st, const std::vector<cv::Point2d>& found, const std::vector<int>& ids,
                   const std::vector<cv::Point2d>& truth, int visible, double ms) {
  st.frames++;
  st.millis.push_back(ms);
  st.visible += visible;
  if (found.empty()) return;
  st.detected++;
  st.found += static_cast<int>(found.size());
  for (std::size_t i = 0; i < found.size(); ++i) {
    const bool known = ids[i] >= 0 && ids[i] < static_cast<int>(truth.size());
    const double e = known ? cv::norm(found[i] - truth[static_cast<std::size_t>(ids[i])]) : 1e9;
    if (e > 2.0) ++st.wrong_ids;
    else st.errors.push_back(e);
  }
}

// Renders ChArUco boards at 2048x2048 (rotations 0..360, tilts to 50 degrees, 94-162 px per square
// unless the condition says otherwise) and prints their table.
void run_charuco_bench(int images, int size_px) {
  struct CharucoCondition {
    std::string name;
    double blur, noise;
    bool hidden;
    double scale_from = 0.55, scale_to = 0.95;  // of the largest board that fits at any rotation
  };
  const std::vector<CharucoCondition> conditions = {{"clean (no blur, no noise)", 0, 0, false},
                                                    {"noise 5 (blur 1)", 1, 5, false},
                                                    {"blur 3, noise 12", 3, 12, false},
                                                    {"partly hidden, 40% (blur 1, noise 5)", 1, 5, true},
                                                    {"small, 43-67 px per square (blur 1, noise 5)", 1, 5, false, 0.25, 0.39}};
  const BoardSpec spec = parse_board_spec("charuco:9x7:40:30:DICT_4X4_50");
  const CharucoBoard& board = spec.charuco_board;
  const cv::Ptr<cv::aruco::CharucoBoard> cvb = cv::aruco::CharucoBoard::create(
      board.cols, board.rows, static_cast<float>(board.square_mm), static_cast<float>(board.marker_mm),
      cv::aruco::getPredefinedDictionary(cv::aruco::DICT_4X4_50));
  const std::vector<std::string> detectors = {"goniocal edge-model", "goniocal Förstner",
                                              "OpenCV interpolateCornersCharuco (cornerSubPix), -0.5 px"};
  const cv::Size size(size_px, size_px);
  std::printf("\nChArUco %s, %dx%d px, %d images per condition\n\n", spec.text().c_str(), size_px, size_px, images);
  std::printf("| condition | detector | detected | corners found / visible | refined | wrong ids | RMS px | p95 px | max px | >0.5 px | median ms |\n");
  std::printf("| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |\n");
  std::fflush(stdout);
  for (std::size_t ci = 0; ci < conditions.size(); ++ci) {
    const CharucoCondition& cond = conditions[ci];
    std::map<std::string, CharucoStats> table;
    std::mt19937 rng(static_cast<unsigned>(5000 + ci));
    std::uniform_real_distribution<double> u(0, 1);
    for (int k = 0; k < images; ++k) {
      const double roll = 360.0 * k / images, tilt = 50 * u(rng), axis = 360 * u(rng);
      const double scale = size_px / 12.0 * (cond.scale_from + (cond.scale_to - cond.scale_from) * u(rng));  // px per square
      const cv::Point2d centre(size_px / 2.0 + (u(rng) - 0.5) * 0.1 * size_px, size_px / 2.0 + (u(rng) - 0.5) * 0.1 * size_px);
      const cv::Matx33d h = make_board_homography({0, 0, double(board.cols), double(board.rows)}, centre, scale, roll, tilt,
                                                  axis, 2.5 * size_px);
      RenderStyle st;
      st.blur_sigma = cond.blur, st.noise_sigma = cond.noise, st.seed = static_cast<std::uint64_t>(7000 + ci * 100 + k);
      const SceneBoard sb{printed_shape(board), std::make_shared<HomographyView>(h), true};
      const std::vector<cv::Point2d> truth = true_corners(sb);
      cv::Mat image = render_scene(size, {sb}, st);
      // The hidden part: everything beyond a line through the board at a random angle, painted
      // the background's grey with the same noise; corners half a square clear of it are visible.
      int visible = static_cast<int>(truth.size());
      if (cond.hidden) {
        const double angle = 2 * CV_PI * u(rng);
        const cv::Point2d n(std::cos(angle), std::sin(angle)), t(-n.y, n.x);
        std::vector<double> along;
        for (const cv::Point2d& p : truth) along.push_back((p - centre).dot(n));
        const double cut = percentile(along, 0.6);
        const double far = 3.0 * size_px;
        const cv::Point2d a = centre + n * cut;
        const std::vector<cv::Point> cover = {a - t * far, a + t * far, a + t * far + n * far, a - t * far + n * far};
        cv::Mat mask = cv::Mat::zeros(size, CV_8U), grey(size, CV_64F);
        cv::fillConvexPoly(mask, cover, 255, cv::LINE_8);
        cv::randn(grey, st.background, std::max(cond.noise, 1e-9));
        cv::Mat grey8;
        grey.convertTo(grey8, CV_8U);
        grey8.copyTo(image, mask);
        visible = 0;
        for (double d : along) visible += d < cut - 0.5 * scale;
      }
      for (Refinement ref : {Refinement::edge_model, Refinement::forstner}) {
        DetectorOptions o;
        o.refinement = ref;
        auto t0 = std::chrono::steady_clock::now();
        const Detection det = detect_board(image, spec, o);
        const double ms = elapsed_ms(t0);
        std::vector<cv::Point2d> pts;
        std::vector<int> ids;
        if (det.ok)
          for (const auto& c : det.corners) pts.push_back(c.position), ids.push_back(c.id);
        CharucoStats& stats = table[detectors[ref == Refinement::edge_model ? 0 : 1]];
        score_charuco(stats, pts, ids, truth, visible, ms);
        if (det.ok) stats.refined = std::max(stats.refined, 0) + det.refined_corners;
      }
      {
        auto t0 = std::chrono::steady_clock::now();
        std::vector<std::vector<cv::Point2f>> markers, rejected;
        std::vector<int> marker_ids, ids;
        std::vector<cv::Point2f> corners;
        cv::aruco::detectMarkers(image, cvb->dictionary, markers, marker_ids, cv::aruco::DetectorParameters::create(), rejected);
        if (!marker_ids.empty()) cv::aruco::interpolateCornersCharuco(markers, marker_ids, image, cvb, corners, ids);
        const double ms = elapsed_ms(t0);
        std::vector<cv::Point2d> pts;
        if (ids.size() >= 4)  // OpenCV 4.6's ChArUco corners put pixel centres at +0.5 (see charuco.cpp)
          for (const auto& c : corners) pts.emplace_back(c.x - 0.5, c.y - 0.5);
        else
          ids.clear();
        score_charuco(table[detectors[2]], pts, ids, truth, visible, ms);
      }
      std::fprintf(stderr, "\rChArUco %s: %d/%d   ", cond.name.c_str(), k + 1, images);
    }
    std::fprintf(stderr, "\n");
    for (const std::string& d : detectors) {
      const CharucoStats& s = table[d];
      double sum = 0;
      int gross = 0;
      for (double e : s.errors) sum += e * e, gross += e > 0.5;
      const double rms = s.errors.empty() ? NAN : std::sqrt(sum / static_cast<double>(s.errors.size()));
      const std::string refined = s.refined < 0 ? "-" : std::to_string(s.refined);
      std::printf("| %s | %s | %d/%d | %d/%d | %s | %d | %.4f | %.4f | %.4f | %d | %.0f |\n", cond.name.c_str(), d.c_str(),
                  s.detected, s.frames, s.found, s.visible, refined.c_str(), s.wrong_ids, rms, percentile(s.errors, 0.95),
                  percentile(s.errors, 1.0), gross, percentile(s.millis, 0.5));
    }
    std::fflush(stdout);
  }
}

}  // namespace

int main(int argc, char** argv) {
  int images = 24, size_px = 2048;
  bool skip_slow = false, charuco_only = false;
  std::string mrgingham = "mrgingham", keep;
  for (int i = 1; i < argc; ++i) {
    std::string a = argv[i];
    if (a == "--images" && i + 1 < argc) images = std::atoi(argv[++i]);
    else if (a == "--size" && i + 1 < argc) size_px = std::atoi(argv[++i]);
    else if (a == "--skip-slow") skip_slow = true;
    else if (a == "--mrgingham" && i + 1 < argc) mrgingham = argv[++i];
    else if (a == "--keep" && i + 1 < argc) keep = argv[++i];
    else if (a == "--charuco-only") charuco_only = true;
    else {
      std::fprintf(stderr, "usage: %s [--images N] [--size PX] [--skip-slow] [--mrgingham PATH] [--keep DIR] [--charuco-only]\n",
                   argv[0]);
      return 2;
    }
  }
  cv::setNumThreads(1);
  const cv::Size size(size_px, size_px);
  std::vector<Condition> conditions;
  auto style = [](double blur, double noise, double black = 30, double white = 220, double vig = 0) {
    RenderStyle s;
    s.blur_sigma = blur, s.noise_sigma = noise, s.black = black, s.white = white, s.vignetting = vig;
    return s;
  };
  conditions.push_back({"clean (no blur, no noise)", style(0, 0)});
  conditions.push_back({"sharp lens (blur 0.7, noise 1)", style(0.7, 1)});
  conditions.push_back({"noise 5 (blur 1)", style(1, 5)});
  conditions.push_back({"blur 3, noise 12", style(3, 12)});
  conditions.push_back({"low contrast 100/150 (blur 1, noise 2)", style(1, 2, 100, 150)});
  conditions.push_back({"vignetting 50% (blur 1, noise 2)", style(1, 2, 30, 220, 0.5)});
  conditions.push_back({"clutter (blur 1, noise 2)", style(1, 2), true, 4});
  conditions.push_back({"no board, clutter (blur 1, noise 2)", style(1, 2), false, 6});
  if (charuco_only) conditions.clear();

  const ImprovedBoard improved;
  const PlainBoard plain{5, 4, 40};
  const PlainBoard square{5, 5, 40};
  const BoardSpec improved_spec = parse_board_spec("improved");
  std::vector<std::string> detectors = {"goniocal edge-model", "goniocal Förstner", "OpenCV classic + cornerSubPix",
                                        "OpenCV SB", "OpenCV SB EXHAUSTIVE|ACCURACY", "mrgingham (5x5 board)"};
  std::map<std::string, std::map<std::string, Stats>> table;
  std::map<std::string, int> classic_timeouts;
  constexpr double kClassicTimeoutSeconds = 20.0;
  std::filesystem::path tmp = keep.empty() ? std::filesystem::temp_directory_path() / "goniocal_chessboard_bench" : std::filesystem::path(keep);
  std::filesystem::create_directories(tmp);

  if (!charuco_only) {
    std::printf("| condition | detector | detected | order as printed | false pos. | RMS px | p95 px | max px | >0.5 px | median ms |\n");
    std::printf("| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |\n");
    std::fflush(stdout);
  }
  for (std::size_t ci = 0; ci < conditions.size(); ++ci) {
    const Condition& cond = conditions[ci];
    std::mt19937 rng(static_cast<unsigned>(1000 + ci));
    std::uniform_real_distribution<double> u(0, 1);
    for (int k = 0; k < images; ++k) {
      double roll = 360.0 * k / images;
      double tilt = cond.max_tilt * u(rng), axis = 360 * u(rng);
      double scale = size_px / 9.5 * (0.45 + 0.4 * u(rng));
      cv::Point2d centre(size_px / 2.0 + (u(rng) - 0.5) * 0.2 * size_px, size_px / 2.0 + (u(rng) - 0.5) * 0.2 * size_px);
      cv::Matx33d h = make_board_homography(improved.extent(), centre, scale, roll, tilt, axis, 2.5 * size_px);
      RenderStyle st = cond.style;
      st.seed = static_cast<std::uint64_t>(ci * 1000 + k + 1);
      std::vector<SceneBoard> background;
      for (int c = 0; c < cond.clutter; ++c) {
        SceneBoard cb = clutter_board(rng, size);
        // Keep clutter off the board: only patches whose centre is far from the board's centre.
        cv::Point2d cc;
        cb.view->board_to_pixel({4, 3}, cc);
        if (cv::norm(cc - centre) < 0.75 * scale * 9.5) continue;
        background.push_back(cb);
      }
      Frame f;
      f.has_board = cond.board;
      auto render_with = [&](const PrintedShape& shape, std::vector<cv::Point2d>& truth) {
        std::vector<SceneBoard> scene = background;
        if (cond.board) {
          SceneBoard sb{shape, std::make_shared<HomographyView>(h), true};
          scene.push_back(sb);
          truth = true_corners(sb);
        }
        return render_scene(size, scene, st);
      };
      auto render_start = std::chrono::steady_clock::now();
      f.improved = render_with(printed_shape(improved), f.truth_improved);
      f.plain = render_with(printed_shape(plain), f.truth_plain);
      f.plain_square = render_with(printed_shape(square), f.truth_square);
      std::fprintf(stderr, "render %.0f ms\n", elapsed_ms(render_start));

      for (Refinement ref : {Refinement::edge_model, Refinement::forstner}) {
        DetectorOptions o;
        o.refinement = ref;
        auto t0 = std::chrono::steady_clock::now();
        Detection det = detect_board(f.improved, improved_spec, o);
        double ms = elapsed_ms(t0);
        std::vector<cv::Point2d> pts;
        std::vector<int> ids;
        if (det.ok) {
          for (const auto& c : det.corners) pts.push_back(c.position), ids.push_back(c.id);
        }
        score(table[cond.name][ref == Refinement::edge_model ? detectors[0] : detectors[1]], pts, ids, f.truth_improved, f.has_board, ms);
        std::fprintf(stderr, "goniocal %.0f ms %s\n", ms, det.reason.c_str());
      }
      auto opencv = [&](const std::string& name, const std::function<bool(std::vector<cv::Point2f>&)>& run) {
        std::vector<cv::Point2f> corners;
        auto t0 = std::chrono::steady_clock::now();
        bool ok = run(corners);
        double ms = elapsed_ms(t0);
        std::vector<cv::Point2d> pts;
        if (ok) {
          for (const auto& c : corners) pts.emplace_back(c);
        }
        score(table[cond.name][name], pts, {}, f.truth_plain, f.has_board, ms);
        std::fprintf(stderr, "%s %.0f ms\n", name.c_str(), ms);
      };
      const cv::Size pattern(plain.inner_cols, plain.inner_rows);
      opencv(detectors[2], [&](std::vector<cv::Point2f>& c) {
        bool timed_out = false;
        bool ok = run_with_timeout([&](std::vector<cv::Point2f>& out) {
          bool found = cv::findChessboardCorners(f.plain, pattern, out,
                                                 cv::CALIB_CB_ADAPTIVE_THRESH | cv::CALIB_CB_NORMALIZE_IMAGE | cv::CALIB_CB_FAST_CHECK);
          if (found) cv::cornerSubPix(f.plain, out, {11, 11}, {-1, -1}, {cv::TermCriteria::EPS + cv::TermCriteria::COUNT, 50, 1e-4});
          return found;
        }, kClassicTimeoutSeconds, c, timed_out);
        if (timed_out) ++classic_timeouts[cond.name];
        return ok;
      });
      opencv(detectors[3], [&](std::vector<cv::Point2f>& c) { return cv::findChessboardCornersSB(f.plain, pattern, c, 0); });
      if (!skip_slow) {
        opencv(detectors[4], [&](std::vector<cv::Point2f>& c) {
          return cv::findChessboardCornersSB(f.plain, pattern, c, cv::CALIB_CB_EXHAUSTIVE | cv::CALIB_CB_ACCURACY);
        });
      }
      // mrgingham: one process per image, --jobs 1.
      std::filesystem::path png = tmp / ("square_" + std::to_string(ci) + "_" + std::to_string(k) + ".png");
      goniocal::imageio::write_image(png.string(), f.plain_square);
      if (!keep.empty()) {
        goniocal::imageio::write_image((tmp / ("improved_" + std::to_string(ci) + "_" + std::to_string(k) + ".png")).string(), f.improved);
        goniocal::imageio::write_image((tmp / ("plain_" + std::to_string(ci) + "_" + std::to_string(k) + ".png")).string(), f.plain);
      }
      std::string cmd = mrgingham + " --gridn 5 --jobs 1 " + png.string() + " 2>/dev/null";
      auto t0 = std::chrono::steady_clock::now();
      std::vector<cv::Point2d> pts;
      if (FILE* p = popen(cmd.c_str(), "r")) {
        char line[512];
        while (std::fgets(line, sizeof line, p)) {
          char name[400];
          double x, y;
          if (line[0] != '#' && std::sscanf(line, "%399s %lf %lf", name, &x, &y) == 3) pts.emplace_back(x, y);
        }
        pclose(p);
      }
      double ms = elapsed_ms(t0);
      score(table[cond.name][detectors[5]], pts, {}, f.truth_square, f.has_board, ms);
      if (keep.empty()) std::filesystem::remove(png);
      std::fprintf(stderr, "\r%s: %d/%d   ", cond.name.c_str(), k + 1, images);
    }
    std::fprintf(stderr, "\n");
  {
    for (const std::string& d : detectors) {
      auto it = table[cond.name].find(d);
      if (it == table[cond.name].end()) continue;
      const Stats& s = it->second;
      double sum = 0;
      int gross = 0;
      for (double e : s.errors) sum += e * e, gross += e > 0.5;
      double rms = s.errors.empty() ? NAN : std::sqrt(sum / static_cast<double>(s.errors.size()));
      if (cond.board) {
        std::printf("| %s | %s | %d/%d | %d/%d | - | %.4f | %.4f | %.4f | %d | %.0f |\n", cond.name.c_str(), d.c_str(), s.detected,
                    s.frames, s.order_ok, s.detected, rms, percentile(s.errors, 0.95), percentile(s.errors, 1.0), gross,
                    percentile(s.millis, 0.5));
      } else {
        std::printf("| %s | %s | - | - | %d/%d | - | - | - | - | %.0f |\n", cond.name.c_str(), d.c_str(), s.false_positive,
                    s.frames, percentile(s.millis, 0.5));
      }
    }
  }
    if (classic_timeouts[cond.name] > 0) std::printf("| %s | (classic detector stopped after %.0f s on %d frames; counted as not found, time = the limit) | | | | | | | | |\n", cond.name.c_str(), kClassicTimeoutSeconds, classic_timeouts[cond.name]);
    std::fflush(stdout);
  }
  run_charuco_bench(images, size_px);
  return 0;
}
