// The live aim view behind `goniocal live` (issue 18): a camera thread that grabs continuously,
// measures the spot in every frame, and keeps the latest frame and numbers for the page. The
// camera thread never waits on a client: pages read a snapshot under a short lock and encode
// their images on the server's threads.
#pragma once

#include <chrono>
#include <memory>
#include <string>

#include "camera/camera.h"
#include "vision/spot.h"
#include "web/server.h"

namespace goniocal::web {

struct LiveOptions {
  vision::SpotOptions spot;
  int view_max_px = 512;   // the whole frame scaled to at most this many pixels a side
  int zoom_half_px = 48;   // the zoom: this many full-resolution pixels either side of the spot
  int trend_length = 120;  // frames kept for the trend of u, v and peak
};

class LiveView {
 public:
  // `camera` configured, not started; the view starts and stops it.
  LiveView(std::unique_ptr<camera::Camera> camera, LiveOptions options);
  ~LiveView();
  LiveView(const LiveView&) = delete;
  LiveView& operator=(const LiveView&) = delete;

  void start();
  void stop();
  // Adds /, the page's files, /api/status, /api/spot, /api/frame.png, /api/zoom.png and
  // POST /api/camera {"exposure_us": X, "gain_db": Y} to `server`.
  void serve(Server& server);
  std::uint64_t frames() const;

 private:
  struct State;
  std::unique_ptr<State> state_;
};

}  // namespace goniocal::web
