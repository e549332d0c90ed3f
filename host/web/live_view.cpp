#include "web/live_view.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <condition_variable>
#include <deque>
#include <fstream>
#include <future>
#include <mutex>
#include <nlohmann/json.hpp>
#include <opencv2/imgproc.hpp>
#include <optional>
#include <sstream>
#include <thread>

#include "imageio/image_codec.h"
#include "io/error.h"
#include "web/page_response.h"

namespace goniocal::web {
namespace {

nlohmann::json number_or_null(double value) { return std::isfinite(value) ? nlohmann::json(value) : nlohmann::json(); }

// 8 bits for display: the top 8 significant bits of a 16-bit frame.
cv::Mat to_8bit(const cv::Mat& image, int bits) {
  if (image.depth() == CV_8U) return image;
  cv::Mat out;
  image.convertTo(out, CV_8U, 1.0 / double(1 << std::max(0, bits - 8)));
  return out;
}

struct Snapshot {
  camera::Frame frame;
  vision::SpotResult spot;
  std::int64_t measured_ns = 0;
};

struct Trend {
  std::uint64_t frame_id;
  double u, v, peak;
};

struct CameraRequest {
  std::optional<double> exposure_us, gain_db;
  std::promise<std::string> done;  // "" or the camera's error
};


}  // namespace

struct LiveView::State {
  std::unique_ptr<camera::Camera> camera;
  LiveOptions options;
  std::thread thread;
  std::atomic<bool> stopping{false};
  mutable std::mutex mutex;  // guards everything below
  std::shared_ptr<const Snapshot> latest;
  std::deque<Trend> trend;
  std::deque<std::int64_t> arrivals;  // host times of the last frames, for the rate
  std::deque<std::shared_ptr<CameraRequest>> requests;
  std::optional<double> exposure_us, gain_db;
  std::string camera_error;  // why the camera thread stopped, if it did
  std::uint64_t frames = 0;

  void apply(CameraRequest& r) {
    try {
      if (r.exposure_us) camera->set_exposure(*r.exposure_us);
      if (r.gain_db) {
        camera->stop();
        camera::CameraConfig config;
        config.gain_db = r.gain_db;
        camera->configure(config);
        camera->start();
      }
      std::lock_guard lock(mutex);
      if (r.exposure_us) exposure_us = r.exposure_us;
      if (r.gain_db) gain_db = r.gain_db;
      r.done.set_value("");
    } catch (const std::exception& e) {
      r.done.set_value(e.what());
    }
  }

  void run() {
    try {
      camera->start();
      while (!stopping) {
        std::shared_ptr<CameraRequest> request;
        {
          std::lock_guard lock(mutex);
          if (!requests.empty()) {
            request = requests.front();
            requests.pop_front();
          }
        }
        if (request) apply(*request);
        std::optional<camera::Frame> frame = camera->next_frame(std::chrono::milliseconds(100));
        if (!frame) continue;
        auto snapshot = std::make_shared<Snapshot>();
        vision::SpotOptions spot_options = options.spot;
        if (spot_options.full_scale == 0) spot_options.full_scale = frame->full_scale();
        snapshot->spot = vision::find_spot(frame->image, spot_options);
        snapshot->measured_ns = camera::host_time_ns();
        snapshot->frame = std::move(*frame);
        std::lock_guard lock(mutex);
        ++frames;
        arrivals.push_back(snapshot->frame.host_timestamp_ns);
        while (arrivals.size() > 30) arrivals.pop_front();
        trend.push_back({snapshot->frame.frame_id, snapshot->spot.u, snapshot->spot.v, snapshot->spot.peak});
        while (trend.size() > static_cast<std::size_t>(options.trend_length)) trend.pop_front();
        latest = std::move(snapshot);
      }
      camera->stop();
    } catch (const std::exception& e) {
      std::lock_guard lock(mutex);
      camera_error = e.what();
    }
    std::lock_guard lock(mutex);
    for (auto& r : requests) r->done.set_value("the camera has stopped: " + camera_error);
    requests.clear();
  }

  nlohmann::json spot_json() const {
    std::lock_guard lock(mutex);
    nlohmann::json j;
    j["frames"] = frames;
    j["camera_error"] = camera_error.empty() ? nlohmann::json() : nlohmann::json(camera_error);
    j["exposure_us"] = exposure_us ? nlohmann::json(*exposure_us) : nlohmann::json();
    j["gain_db"] = gain_db ? nlohmann::json(*gain_db) : nlohmann::json();
    double rate = 0;
    if (arrivals.size() > 1 && arrivals.back() > arrivals.front())
      rate = double(arrivals.size() - 1) * 1e9 / double(arrivals.back() - arrivals.front());
    j["frames_per_s"] = rate;
    if (!latest) {
      j["frame"] = nullptr;
      return j;
    }
    const auto& f = latest->frame;
    const auto& s = latest->spot;
    const int full_scale = options.spot.full_scale ? options.spot.full_scale : f.full_scale();
    j["frame"] = {{"id", f.frame_id}, {"width", f.image.cols}, {"height", f.image.rows}, {"bits", f.bits},
                  {"full_scale", full_scale}, {"host_timestamp_ns", f.host_timestamp_ns}};
    const double brightest = s.peak + s.background;
    j["spot"] = {{"u", number_or_null(s.has_centre() ? s.u : NAN)},
                 {"v", number_or_null(s.has_centre() ? s.v : NAN)},
                 {"peak", s.peak},
                 {"background", s.background},
                 {"fraction_of_full_scale", brightest / full_scale},
                 {"saturated", (s.flags & vision::spot_saturated) != 0},
                 {"snr", s.snr},
                 {"size", s.size},
                 {"usable", s.usable()},
                 {"flags", vision::spot_flag_names(s.flags)}};
    nlohmann::json t = nlohmann::json::array();
    for (const auto& p : trend)
      t.push_back({{"frame_id", p.frame_id}, {"u", number_or_null(p.u)}, {"v", number_or_null(p.v)}, {"peak", p.peak}});
    j["trend"] = std::move(t);
    return j;
  }

  std::shared_ptr<const Snapshot> snapshot() const {
    std::lock_guard lock(mutex);
    return latest;
  }
};

LiveView::LiveView(std::unique_ptr<camera::Camera> camera, LiveOptions options) : state_(std::make_unique<State>()) {
  state_->camera = std::move(camera);
  state_->options = std::move(options);
}

LiveView::~LiveView() { stop(); }

void LiveView::start() {
  state_->thread = std::thread([s = state_.get()] { s->run(); });
}

void LiveView::stop() {
  if (!state_->thread.joinable()) return;
  state_->stopping = true;
  state_->thread.join();
}

std::uint64_t LiveView::frames() const {
  std::lock_guard lock(state_->mutex);
  return state_->frames;
}

void LiveView::serve(Server& server) {
  State* s = state_.get();
  const std::string token = server.options().token;
  server.get("/", [token](const Request&) { return page_file("live.html", token); });
  for (const std::string name : {"live.js", "live.css"}) server.get("/" + name, [name](const Request&) { return page_file(name); });
  serve_chart_js(server);
  server.get("/api/spot", [s](const Request&) { return Response{200, "application/json", s->spot_json().dump()}; });
  server.get("/api/status", [s](const Request&) {
    const camera::CameraInfo info = s->camera->info();
    const camera::StreamStats st = s->camera->stats();
    nlohmann::json j = {{"camera", {{"backend", info.backend}, {"id", info.id}, {"vendor", info.vendor}, {"model", info.model},
                                    {"serial", info.serial}}},
                        {"stream", {{"frames", st.frames}, {"failed_frames", st.failed_frames}, {"timeouts", st.timeouts},
                                    {"underruns", st.underruns}, {"lost_frame_ids", st.lost_frame_ids}}}};
    return Response{200, "application/json", j.dump()};
  });
  server.get("/api/frame.png", [s](const Request&) {
    const auto snap = s->snapshot();
    if (!snap) return json_error(404, "no frame yet");
    const cv::Mat& image = snap->frame.image;
    const double scale = std::min(1.0, double(s->options.view_max_px) / std::max(image.cols, image.rows));
    cv::Mat view;
    if (scale < 1.0)
      cv::resize(image, view, cv::Size(), scale, scale, cv::INTER_AREA);
    else
      view = image;
    return Response{200, "image/png", imageio::encode_png(to_8bit(view, snap->frame.bits))};
  });
  server.get("/api/zoom.png", [s](const Request&) {
    const auto snap = s->snapshot();
    if (!snap) return json_error(404, "no frame yet");
    const cv::Mat& image = snap->frame.image;
    const int half = s->options.zoom_half_px;
    const double cu = snap->spot.has_centre() ? snap->spot.u : image.cols / 2.0;
    const double cv_ = snap->spot.has_centre() ? snap->spot.v : image.rows / 2.0;
    const cv::Rect want(static_cast<int>(std::lround(cu)) - half, static_cast<int>(std::lround(cv_)) - half, 2 * half + 1, 2 * half + 1);
    const cv::Rect roi = want & cv::Rect(0, 0, image.cols, image.rows);
    if (roi.empty()) return json_error(404, "no pixels around the spot");
    return Response{200, "image/png", imageio::encode_png(to_8bit(image(roi).clone(), snap->frame.bits))};
  });
  server.post("/api/camera", [s](const Request& r) {
    nlohmann::json body;
    try {
      body = nlohmann::json::parse(r.body);
    } catch (const std::exception&) {
      return json_error(400, "the body is not JSON");
    }
    if (!body.is_object()) return json_error(400, "the body must be an object {\"exposure_us\": X, \"gain_db\": Y}");
    auto request = std::make_shared<CameraRequest>();
    for (const auto& [key, value] : body.items()) {
      if (key != "exposure_us" && key != "gain_db") return json_error(400, "unknown field '" + key + "'");
      if (!value.is_number() || !std::isfinite(value.get<double>()) || value.get<double>() < 0 ||
          (key == "exposure_us" && value.get<double>() <= 0))
        return json_error(400, key + ": expected a finite number" + std::string(key == "exposure_us" ? " > 0" : " >= 0"));
      (key == "exposure_us" ? request->exposure_us : request->gain_db) = value.get<double>();
    }
    if (!request->exposure_us && !request->gain_db) return json_error(400, "nothing to set: give exposure_us or gain_db");
    auto done = request->done.get_future();
    {
      std::lock_guard lock(s->mutex);
      if (!s->camera_error.empty()) return json_error(503, "the camera has stopped: " + s->camera_error);
      s->requests.push_back(request);
    }
    if (done.wait_for(std::chrono::seconds(5)) != std::future_status::ready)
      return json_error(503, "the camera did not take the setting within 5 s");
    const std::string error = done.get();
    if (!error.empty()) return json_error(409, error);
    return Response{200, "application/json", s->spot_json().dump()};
  });
}

}  // namespace goniocal::web
