// Time of goniocal's detector per frame, single-threaded, on image files (e.g. the frames
// chessboard_bench --keep writes): each image is loaded once and detected --repeat times; prints
// the median wall-clock and thread-CPU time per image and over all (on a shared machine the CPU
// time is the one that does not count the waits for a core). For profiling and the speed target.
// --detector opencv-sb | opencv-classic times OpenCV's findChessboardCornersSB (default flags) or
// findChessboardCorners + cornerSubPix instead, on a plain board's inner-corner size (the
// baseline: chessboard_bench --keep writes the same scenes with a plain board as plain_*.png).
//
//   detect_timing [--board SPEC] [--detector goniocal|opencv-sb|opencv-classic] [--repeat N] IMAGE...
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <opencv2/calib3d.hpp>
#include <opencv2/core/utility.hpp>
#include <opencv2/imgproc.hpp>
#include <ctime>
#include <string>
#include <vector>

#include "chessboard/detect.h"

using namespace goniocal::chessboard;

namespace {
double thread_cpu_ms() {
  timespec t{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) * 1e3 + static_cast<double>(t.tv_nsec) * 1e-6;
}
}  // namespace

int main(int argc, char** argv) {
  std::string board = "improved", detector = "goniocal";
  int repeat = 5;
  std::vector<std::string> images;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--board" && i + 1 < argc) board = argv[++i];
    else if (a == "--detector" && i + 1 < argc) detector = argv[++i];
    else if (a == "--repeat" && i + 1 < argc) repeat = std::max(1, std::atoi(argv[++i]));
    else if (!a.empty() && a[0] == '-') {
      std::fprintf(stderr, "usage: %s [--board SPEC] [--detector goniocal|opencv-sb|opencv-classic] [--repeat N] IMAGE...\n",
                   argv[0]);
      return 2;
    } else images.push_back(a);
  }
  if (detector != "goniocal" && detector != "opencv-sb" && detector != "opencv-classic") {
    std::fprintf(stderr, "unknown --detector '%s' (goniocal, opencv-sb or opencv-classic)\n", detector.c_str());
    return 2;
  }
  cv::setNumThreads(1);
  const BoardSpec spec = parse_board_spec(board);
  if (detector != "goniocal" && (spec.improved || spec.charuco)) {
    std::fprintf(stderr, "--detector %s needs a plain board (--board plain:COLSxROWS)\n", detector.c_str());
    return 2;
  }
  const cv::Size pattern(spec.plain_board.inner_cols, spec.plain_board.inner_rows);
  auto detect = [&](const cv::Mat& image) {
    if (detector == "goniocal") return detect_board(image, spec).ok;
    std::vector<cv::Point2f> corners;
    if (detector == "opencv-sb") return cv::findChessboardCornersSB(image, pattern, corners, 0);
    const bool found = cv::findChessboardCorners(
        image, pattern, corners, cv::CALIB_CB_ADAPTIVE_THRESH | cv::CALIB_CB_NORMALIZE_IMAGE | cv::CALIB_CB_FAST_CHECK);
    if (found)
      cv::cornerSubPix(image, corners, {11, 11}, {-1, -1}, {cv::TermCriteria::EPS + cv::TermCriteria::COUNT, 50, 1e-4});
    return found;
  };
  std::vector<double> all, all_cpu;
  for (const std::string& path : images) {
    const cv::Mat image = load_grey_image(path);
    std::vector<double> ms, cpu;
    bool found = false;
    for (int k = 0; k < repeat; ++k) {
      const auto t0 = std::chrono::steady_clock::now();
      const double c0 = thread_cpu_ms();
      found = detect(image);
      cpu.push_back(thread_cpu_ms() - c0);
      ms.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
    }
    std::sort(ms.begin(), ms.end());
    std::sort(cpu.begin(), cpu.end());
    all.push_back(ms[ms.size() / 2]);
    all_cpu.push_back(cpu[cpu.size() / 2]);
    std::printf("%s: %s, median %.1f ms wall, %.1f ms CPU over %d\n", path.c_str(), found ? "board" : "no board",
                ms[ms.size() / 2], cpu[cpu.size() / 2], repeat);
  }
  std::sort(all.begin(), all.end());
  std::sort(all_cpu.begin(), all_cpu.end());
  if (!all.empty())
    std::printf("median over %zu images: %.1f ms wall, %.1f ms CPU\n", all.size(), all[all.size() / 2],
                all_cpu[all_cpu.size() / 2]);
  return 0;
}
