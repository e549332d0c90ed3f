// Time of goniocal's detector per frame, single-threaded, on image files (e.g. the frames
// chessboard_bench --keep writes): each image is loaded once and detected --repeat times; prints
// the median wall-clock and thread-CPU time per image and over all (on a shared machine the CPU
// time is the one that does not count the waits for a core). For profiling and the speed target.
//
//   detect_timing [--board SPEC] [--repeat N] IMAGE...
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <opencv2/core/utility.hpp>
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
  std::string board = "improved";
  int repeat = 5;
  std::vector<std::string> images;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--board" && i + 1 < argc) board = argv[++i];
    else if (a == "--repeat" && i + 1 < argc) repeat = std::max(1, std::atoi(argv[++i]));
    else if (!a.empty() && a[0] == '-') {
      std::fprintf(stderr, "usage: %s [--board SPEC] [--repeat N] IMAGE...\n", argv[0]);
      return 2;
    } else images.push_back(a);
  }
  cv::setNumThreads(1);
  const BoardSpec spec = parse_board_spec(board);
  std::vector<double> all, all_cpu;
  for (const std::string& path : images) {
    const cv::Mat image = load_grey_image(path);
    std::vector<double> ms, cpu;
    Detection det;
    for (int k = 0; k < repeat; ++k) {
      const auto t0 = std::chrono::steady_clock::now();
      const double c0 = thread_cpu_ms();
      det = detect_board(image, spec);
      cpu.push_back(thread_cpu_ms() - c0);
      ms.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
    }
    std::sort(ms.begin(), ms.end());
    std::sort(cpu.begin(), cpu.end());
    all.push_back(ms[ms.size() / 2]);
    all_cpu.push_back(cpu[cpu.size() / 2]);
    std::printf("%s: %s, median %.1f ms wall, %.1f ms CPU over %d\n", path.c_str(), det.ok ? "board" : "no board",
                ms[ms.size() / 2], cpu[cpu.size() / 2], repeat);
  }
  std::sort(all.begin(), all.end());
  std::sort(all_cpu.begin(), all_cpu.end());
  if (!all.empty())
    std::printf("median over %zu images: %.1f ms wall, %.1f ms CPU\n", all.size(), all[all.size() / 2],
                all_cpu[all_cpu.size() / 2]);
  return 0;
}
