// Spot centroiding speed: full-frame search and ROI centroid at 2048x2048 Mono8/Mono16 against
// one cv::sum pass over the frame, on fresh seeded random scenes; frames per second through the pipeline; and the same
// through Aravis's fake GigE camera on loopback (software trigger to spot result).
//   bench_spot_speed [--no-aravis | --frames-only] [--seed N] [--scenes N] [--profile WHAT] [--dump N]
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <functional>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include "camera/spot_pipeline.h"
#include "fake_gige_camera.h"
#include "vision/spot.h"
#include "vision/spot_render.h"

using namespace goniocal;
using Clock = std::chrono::steady_clock;

namespace {

double median_ms(int runs, const std::function<void()>& f) {
  std::vector<double> t;
  for (int i = 0; i < runs; ++i) {
    const auto start = Clock::now();
    f();
    t.push_back(std::chrono::duration<double, std::milli>(Clock::now() - start).count());
  }
  std::sort(t.begin(), t.end());
  return t[t.size() / 2];
}

cv::Mat frame_2048(int bits, double u, double v, std::uint64_t seed, double sigma = 2.0, double peak_scale = 1.0,
                   double slope_u = -1, double slope_v = 0) {
  vision::SpotScene scene;
  scene.width = scene.height = 2048;
  scene.bits = bits;
  scene.full_scale = bits == 8 ? 255 : 4095;
  scene.background = bits == 8 ? 20 : 300;
  scene.slope_u = slope_u >= 0 ? slope_u : bits == 8 ? 0.002 : 0.03;
  scene.slope_v = slope_v;
  scene.read_noise = bits == 8 ? 1.5 : 20;
  const double peak = (bits == 8 ? 150 : 2500) * peak_scale;
  scene.spots = {{u, v, peak * 2 * M_PI * sigma * sigma, sigma, vision::SpotShape::gaussian}};
  scene.seed = seed;
  return vision::render_spot_image(scene);
}

// Serves pre-rendered frames at `fps` (0: as fast as they are asked for, the pipeline's limit).
class MemoryCamera final : public camera::Camera {
 public:
  MemoryCamera(std::vector<cv::Mat> frames, double fps) : frames_(std::move(frames)), fps_(fps) {}
  camera::CameraInfo info() const override { return {"memory", "bench", "", "", "", "", "", false, ""}; }
  void configure(const camera::CameraConfig&) override {}
  void start() override {}
  void stop() override {}
  std::optional<camera::Frame> next_frame(std::chrono::milliseconds) override {
    if (fps_ > 0) {
      due_ = std::max(due_, Clock::now()) ;
      std::this_thread::sleep_until(due_);
      due_ += std::chrono::microseconds(std::int64_t(1e6 / fps_));
    }
    camera::Frame f;
    f.image = frames_[next_ % frames_.size()].clone();  // a camera hands out a fresh buffer
    f.bits = f.image.depth() == CV_8U ? 8 : 12;
    f.frame_id = next_++;
    return f;
  }
  void software_trigger() override {}
  void set_exposure(double) override {}
  camera::StreamStats stats() const override { return {}; }

 private:
  std::vector<cv::Mat> frames_;
  double fps_;
  Clock::time_point due_ = Clock::now();
  std::uint64_t next_ = 0;
};

// Fresh random scenes (seeded, the seed printed): spot centre anywhere at least 64 px inside,
// sigma 1-2.5 px, peak 0.5-1x of the nominal, background slopes up to 0.005 (8-bit) / 0.05 DN/px.
// Per scene: median of 11 full-frame calls, of 11 cv::sum passes over the same frame (the
// baseline: one pass over every pixel) and of 201 ROI calls predicted 0-3 px off.
void bench_frames(std::uint64_t seed, int scenes) {
  std::printf("# frames: %d random scenes per format, seed %llu\n", scenes, (unsigned long long)seed);
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> where(64.0, 2048.0 - 64.0), sigma(1.0, 2.5), scale(0.5, 1.0), off(-3.0, 3.0),
      slope(-1.0, 1.0);
  for (int bits : {8, 16}) {
    std::vector<double> full_ms, sum_ms, roi_ms, ratio, roi_ratio, err_full, err_roi;
    for (int k = 0; k < scenes; ++k) {
      const double u = where(rng), v = where(rng), s = sigma(rng), p = scale(rng);
      const double su = std::abs(slope(rng)) * (bits == 8 ? 0.005 : 0.05), sv = slope(rng) * (bits == 8 ? 0.005 : 0.05);
      const cv::Mat image = frame_2048(bits, u, v, rng(), s, p, su, sv);
      vision::SpotOptions options;
      options.full_scale = bits == 8 ? 255 : 4095;
      const double pass = median_ms(11, [&] { volatile double m = cv::sum(image)[0]; (void)m; });
      const double full = median_ms(11, [&] { vision::find_spot(image, options); });
      vision::SpotOptions roi = options;
      roi.predicted = cv::Point2d(u + off(rng), v + off(rng));
      const double near = median_ms(201, [&] { vision::find_spot(image, roi); });
      const vision::SpotResult a = vision::find_spot(image, options), b = vision::find_spot(image, roi);
      full_ms.push_back(full);
      sum_ms.push_back(pass);
      roi_ms.push_back(near);
      ratio.push_back(full / pass);
      roi_ratio.push_back(full / near);
      err_full.push_back(std::hypot(a.u - u, a.v - v));
      err_roi.push_back(std::hypot(b.u - u, b.v - v));
    }
    auto median = [](std::vector<double> x) {
      std::sort(x.begin(), x.end());
      return x[x.size() / 2];
    };
    auto worst = [](const std::vector<double>& x) { return *std::max_element(x.begin(), x.end()); };
    std::printf("2048x2048 %-6s full-frame find_spot %7.3f ms | cv::sum(frame) %6.3f ms | full / sum median %5.2f "
                "(worst %5.2f) | ROI(r=32) %6.4f ms (1/%.0f of full) | |error| full max %.4f px, ROI max %.4f px\n",
                bits == 8 ? "Mono8" : "Mono16", median(full_ms), median(sum_ms), median(ratio), worst(ratio),
                median(roi_ms), median(roi_ratio), worst(err_full), worst(err_roi));
  }
}

// --dump N: every field of find_spot's result, to 17 digits, on N random scenes per format at
// several sizes (ROI and full frame, each estimator): two builds' outputs compared with cmp show
// that a speed-up changed no result.
void dump_results(std::uint64_t seed, int scenes) {
  std::printf("# dump: %d scenes per format, seed %llu\n", scenes, (unsigned long long)seed);
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  const int sizes[][2] = {{96, 96}, {200, 150}, {640, 480}, {2048, 2048}};
  for (int bits : {8, 16})
    for (int k = 0; k < scenes; ++k) {
      vision::SpotScene scene;
      const auto& size = sizes[k % 4];
      scene.width = size[0];
      scene.height = size[1];
      scene.bits = bits;
      scene.full_scale = bits == 8 ? 255 : 4095;
      scene.background = bits == 8 ? 5 + 30 * unit(rng) : 100 + 400 * unit(rng);
      scene.slope_u = (unit(rng) - 0.5) * (bits == 8 ? 0.02 : 0.2);
      scene.slope_v = (unit(rng) - 0.5) * (bits == 8 ? 0.02 : 0.2);
      scene.read_noise = bits == 8 ? 0.5 + 2 * unit(rng) : 5 + 20 * unit(rng);
      const double sigma = 0.6 + 2.5 * unit(rng), u = 10 + (size[0] - 20) * unit(rng), v = 10 + (size[1] - 20) * unit(rng);
      const double peak = (bits == 8 ? 260 : 4200) * unit(rng);  // from the noise up to saturating
      scene.spots = {{u, v, peak * 2 * M_PI * sigma * sigma, sigma,
                      k % 5 == 4 ? vision::SpotShape::disc : vision::SpotShape::gaussian}};
      scene.electrons_per_dn = k % 3 == 0 ? 0.0 : 1.0;
      for (int h = 0; h < k % 4; ++h)  // hot pixels, some beside the spot
        scene.hot_pixels.push_back({int(h == 0 ? u + 3 : (size[0] - 1) * unit(rng)), int(h == 0 ? v : (size[1] - 1) * unit(rng)),
                                    (bits == 8 ? 200 : 3000) * unit(rng)});
      scene.seed = rng();
      const cv::Mat image = vision::render_spot_image(scene);
      for (auto estimator : {vision::SpotEstimator::thresholded_centroid, vision::SpotEstimator::iterative_weighted,
                             vision::SpotEstimator::gaussian_fit})
        for (bool roi : {false, true}) {
          vision::SpotOptions options;
          options.full_scale = scene.full_scale;
          options.estimator = estimator;
          if (roi) options.predicted = cv::Point2d(u + 6 * unit(rng) - 3, v + 6 * unit(rng) - 3);
          const vision::SpotResult r = vision::find_spot(image, options);
          std::printf("%d %d %dx%d %s %s u %.17g v %.17g peak %.17g snr %.17g size %.17g flux %.17g bg %.17g noise %.17g "
                      "px %d cand %d hot %d flags %u\n",
                      bits, k, size[0], size[1], vision::to_string(estimator), roi ? "roi" : "full", r.u, r.v, r.peak,
                      r.snr, r.size, r.flux, r.background, r.noise, r.pixels, r.candidates, r.hot_pixels_removed, r.flags);
        }
    }
}

// --profile full8|full16|roi8|roi16: one scene, find_spot in a loop for 10 s (for perf record).
int profile_loop(const std::string& what, std::uint64_t seed) {
  const int bits = what.back() == '6' ? 16 : 8;
  const cv::Mat image = frame_2048(bits, 1021.37, 987.62, seed);
  vision::SpotOptions options;
  options.full_scale = bits == 8 ? 255 : 4095;
  if (what.rfind("roi", 0) == 0) options.predicted = cv::Point2d(1019.0, 990.0);
  long calls = 0;
  const auto start = Clock::now();
  while (Clock::now() - start < std::chrono::seconds(10)) {
    vision::find_spot(image, options);
    ++calls;
  }
  std::printf("%s: %ld calls, %.4f ms each\n", what.c_str(), calls, 1e4 / double(calls));
  return 0;
}

void bench_pipeline() {
  for (int bits : {8, 16}) {
    std::vector<cv::Mat> frames;
    for (int i = 0; i < 4; ++i) frames.push_back(frame_2048(bits, 1000.3 + 3 * i, 990.7 - 2 * i, 10 + i));
    // Baseline in the same run: one thread, ROI centroid, no grab thread, no copies.
    vision::SpotOptions roi;
    roi.full_scale = bits == 8 ? 255 : 4095;
    roi.predicted = cv::Point2d(1003, 988);
    int k = 0;
    const double serial = median_ms(101, [&] { vision::find_spot(frames[k++ % 4], roi); });
    for (double fps : {0.0, 100.0})
    for (int workers : {1, 2}) {
      for (bool track : {true, false}) {
        if (fps == 0.0 && !track) continue;
        MemoryCamera camera(frames, fps);
        camera::PipelineOptions options;
        options.workers = workers;
        options.track_roi = track;
        options.queue_capacity = 4;
        camera::SpotPipeline pipeline(camera, options);
        int results = 0;
        const auto start = Clock::now();
        while (Clock::now() - start < std::chrono::seconds(2))
          if (pipeline.next(std::chrono::milliseconds(1000))) ++results;
        const double seconds = std::chrono::duration<double>(Clock::now() - start).count();
        pipeline.stop();
        const camera::PipelineStats s = pipeline.stats();
        std::printf("pipeline 2048x2048 %-6s offered %-9s workers %d %-10s %7.1f results/s (grabbed %llu, dropped %llu) | "
                    "single-thread ROI loop %7.1f frames/s\n",
                    bits == 8 ? "Mono8" : "Mono16", fps > 0 ? "100 fps" : "unpaced", workers,
                    track ? "ROI" : "full-frame", results / seconds,
                    (unsigned long long)s.grabbed, (unsigned long long)s.dropped, 1000.0 / serial);
      }
    }
  }
}

void bench_aravis(int width, int height) {
  testing::FakeGigECamera fake("GBS");
  vision::SpotScene scene;
  scene.width = width;
  scene.height = height;
  scene.background = 15;
  scene.read_noise = 1.0;
  scene.spots = {{width / 2.0 + 0.3, height / 2.0 - 0.4, 150 * 2 * M_PI * 4.0, 2.0, vision::SpotShape::gaussian}};
  const cv::Mat spot = vision::render_spot_image(scene);
  fake.paint_with([&](std::uint8_t* data, std::size_t size, int w, int h, ArvPixelFormat, double) {
    if (w == spot.cols && h == spot.rows && size >= spot.total()) std::memcpy(data, spot.data, spot.total());
  });
  auto cam = camera::open_camera(fake.serial());
  camera::CameraConfig config;
  config.pixel_format = camera::PixelFormat::mono8;
  config.roi = cv::Rect(0, 0, width, height);
  config.trigger.mode = camera::TriggerMode::software;
  config.buffer_count = 16;
  cam->configure(config);
  cam->start();
  camera::SpotPipeline pipeline(*cam, camera::PipelineOptions{});
  std::vector<double> latency;
  int lost = 0;
  const int n = 100;
  const auto start = Clock::now();
  for (int i = 0; i < n; ++i) {
    const auto t0 = Clock::now();
    cam->software_trigger();
    std::optional<camera::SpotMeasurement> m = pipeline.next(std::chrono::milliseconds(1000));
    if (!m || !m->spot.usable()) {
      ++lost;
      continue;
    }
    latency.push_back(std::chrono::duration<double, std::milli>(Clock::now() - t0).count());
  }
  const double seconds = std::chrono::duration<double>(Clock::now() - start).count();
  pipeline.stop();
  std::sort(latency.begin(), latency.end());
  const camera::StreamStats s = cam->stats();
  std::printf("aravis fake GigE %dx%d Mono8 software trigger -> spot: %.1f results/s, latency median %.2f ms, "
              "p90 %.2f ms, lost %d/%d, failed frames %llu, missing packets %llu\n",
              width, height, (n - lost) / seconds, latency.empty() ? 0.0 : latency[latency.size() / 2],
              latency.empty() ? 0.0 : latency[latency.size() * 9 / 10], lost, n,
              (unsigned long long)s.failed_frames, (unsigned long long)s.missing_packets);
}

}  // namespace

int main(int argc, char** argv) {
  bool aravis = true, pipeline = true;
  std::uint64_t seed = std::random_device{}();
  int scenes = 9;
  std::string profile;
  int dump = 0;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--no-aravis") aravis = false;
    else if (a == "--frames-only") aravis = pipeline = false;
    else if (a == "--seed" && i + 1 < argc) seed = std::strtoull(argv[++i], nullptr, 10);
    else if (a == "--scenes" && i + 1 < argc) scenes = std::max(1, std::atoi(argv[++i]));
    else if (a == "--profile" && i + 1 < argc) profile = argv[++i];
    else if (a == "--dump" && i + 1 < argc) dump = std::max(1, std::atoi(argv[++i]));
    else {
      std::fprintf(stderr, "usage: bench_spot_speed [--no-aravis | --frames-only] [--seed N] [--scenes N] [--profile full8|full16|roi8|roi16] [--dump N]\n");
      return 2;
    }
  }
  if (!profile.empty()) return profile_loop(profile, seed);
  if (dump) {
    dump_results(seed, dump);
    return 0;
  }
  bench_frames(seed, scenes);
  if (pipeline) bench_pipeline();
  if (aravis) {
    bench_aravis(640, 480);
    bench_aravis(2048, 2048);
  }
  return 0;
}
