// Measuring one position: see session.h.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>

#include "acquisition/retry.h"
#include "acquisition/session.h"
#include "camera/exposure_control.h"
#include "imageio/image_codec.h"
#include "io/atomic_file.h"
#include "io/error.h"
#include "vision/spot_average.h"

namespace goniocal::acquisition {

using namespace std::chrono_literals;

void Session::configure_roi(const std::optional<Eigen::Vector2d>& centre, int size_override) {
  cv::Rect wanted(0, 0, plan_.image_width, plan_.image_height);
  const int roi_size = size_override > 0 ? size_override : options_.roi_size;
  if (centre && roi_size > 0) {
    const int size = std::min({roi_size, plan_.image_width, plan_.image_height});
    // Offsets on a 4-pixel grid: what GigE Vision cameras commonly require.
    const int x = std::clamp(static_cast<int>(std::lround((*centre)[0])) - size / 2, 0, plan_.image_width - size) & ~3;
    const int y = std::clamp(static_cast<int>(std::lround((*centre)[1])) - size / 2, 0, plan_.image_height - size) & ~3;
    wanted = cv::Rect(x, y, size, size);
  }
  if (wanted == roi_) return;
  if (roi_.area() > 0) frames_.settle(*camera_);  // a frame owed by the old ROI must not be read with the new one
  if (roi_.area() > 0 && wanted.size() == roi_.size() && camera_->move_roi(wanted.tl())) {
    roi_ = wanted;
    return;
  }
  camera_->stop();
  camera::CameraConfig config;
  config.pixel_format = camera::PixelFormat::mono8;
  config.exposure_us = exposure_us_;
  config.roi = wanted;
  config.trigger.mode = camera::TriggerMode::hardware;
  config.trigger.line = options_.trigger_line;
  camera_->configure(config);
  camera_->start();
  roi_ = wanted;
  prime_stream();
}

// The first frame of a freshly started GigE Vision stream arrives incomplete (seen with Aravis
// 0.8's fake camera on loopback, every time): one throw-away trigger after each start keeps it
// from costing a position its attempt.
void Session::prime_stream() {
  frames_.settle(*camera_);
  try {
    rig_->trigger(kPrimeTriggerTimeout);
  } catch (const rig::RigTimeout&) {
    // no event: the frame (if any) is still read below, and the position's own trigger follows
  } catch (const rig::RigFault&) {
    stop_for_person("the rig faulted while the camera stream started");
  } catch (const rig::FaultActive&) {
    stop_for_person("the rig refused the trigger that starts the camera stream");
  }
  frames_.take_one(*camera_, kPrimeTimeout);
}

template <typename RigStep>
rig::Triggered Session::rig_step(const PlannedPosition& position, RigStep&& step) {
  try {
    const rig::Triggered triggered = step();
    last_triggered_ns_ = now_ns();  // the TRIGGERED event is in: the host's part of the position starts
    return triggered;
  } catch (const rig::SettleTimeout& e) {
    // A table that did not settle in time is worth another try; a limit, an E-stop or a
    // driver fault needs a person.
    throw Retry{"settle_timeout", e.what()};
  } catch (const rig::RigFault&) {
    stop_for_person("the rig faulted at position " + std::to_string(position.index));
  } catch (const rig::FaultActive&) {
    stop_for_person("the rig refused position " + std::to_string(position.index));
  } catch (const rig::RigTimeout&) {
    throw Retry{"no_trigger", "no trigger event within " + std::to_string(kMoveTimeout.count()) + " s"};
  }
}

// The move that ends in a trigger once the encoders say the table has settled.
rig::Triggered Session::move_to(const PlannedPosition& position) {
  frames_.settle(*camera_);  // a late frame of an abandoned attempt must not be taken for this one
  return rig_step(position, [&] { return rig_->move_and_trigger(position.psi_deg, position.phi_deg); });
}

rig::Triggered Session::fire_trigger(const PlannedPosition& position) {
  frames_.settle(*camera_);
  return rig_step(position, [&] { return rig_->trigger(); });
}

Session::Shot Session::shoot(const rig::Triggered& trigger) {
  Shot shot;
  shot.trigger = trigger;
  shot.frame = await_frame(trigger.trigger_count);
  vision::SpotOptions spot_options;
  spot_options.full_scale = shot.frame.full_scale();
  shot.spot = vision::find_spot(shot.frame.image, spot_options);
  shot.spot.u += roi_.x;
  shot.spot.v += roi_.y;
  return shot;
}

Observation Session::measure(const PlannedPosition& position) {
  std::optional<Eigen::Vector2d> predicted;
  if (!full_frame_next_) predicted = predictor_.predict(position.psi_deg, position.phi_deg);
  full_frame_next_ = false;
  const std::vector<TileCentre> tiles =
      predicted ? std::vector<TileCentre>{} : search_tiles(plan_.image_width, plan_.image_height, search_tile_);
  configure_roi(predicted ? predicted : Eigen::Vector2d(tiles.front().x, tiles.front().y), predicted ? 0 : search_tile_);
  Shot shot = shoot(move_to(position));

  if (!predicted) {  // search the tiles until the spot shows, then centre on it
    for (size_t i = 1; !shot.spot.has_centre(); ++i) {
      if (i == tiles.size()) throw Retry{"spot_not_found", "no spot anywhere on the sensor (is the LED on and in view?)"};
      configure_roi(Eigen::Vector2d(tiles[i].x, tiles[i].y), search_tile_);
      shot = shoot(fire_trigger(position));
    }
    configure_roi(Eigen::Vector2d(shot.spot.u, shot.spot.v));
    shot = shoot(fire_trigger(position));
  }

  std::vector<vision::SpotResult> spots;
  std::vector<rig::Triggered> triggers;
  camera::Frame first_frame;
  for (int k = 0; k < plan_.exposures_per_position; ++k) {
    if (k > 0) shot = shoot(fire_trigger(position));
    const vision::SpotResult& spot = shot.spot;
    if (!spot.usable()) {
      std::string why;
      for (const auto& n : vision::spot_flag_names(spot.flags)) why += (why.empty() ? "" : ",") + n;
      if (spot.flags & (vision::spot_truncated | vision::spot_none)) {
        full_frame_next_ = true;  // the prediction was off: search the sensor once
        predictor_.clear_correction();
      }
      if (spot.flags & vision::spot_saturated) exposure_us_ *= 0.5;
      throw Retry{"spot_unusable", "spot not usable (" + why + ")"};
    }
    const camera::ExposureStep step = camera::next_exposure(exposure_us_, spot, shot.frame.full_scale());
    if (!step.settled && !step.at_limit) {
      exposure_us_ = step.exposure_us;
      camera_->set_exposure(exposure_us_);
    }
    if (k == 0) {
      if (plan_.keep_frames) keep_frame(position, shot.frame);
      first_frame = std::move(shot.frame);
    }
    spots.push_back(spot);
    triggers.push_back(shot.trigger);
  }

  Observation o = record(position, triggers, first_frame);
  // Every exposure here is usable (an unusable one was retried above): their mean, with the
  // scatter of one exposure as the position's noise.
  const vision::SpotAverage mean = vision::average_spots(spots);
  o.u = mean.u;
  o.v = mean.v;
  o.sigma_u = mean.std_u;
  o.sigma_v = mean.std_v;
  o.peak = mean.peak;
  o.snr = mean.snr;
  o.size = mean.size;
  o.spot_flags = mean.flags;
  return o;
}

Observation Session::record(const PlannedPosition& position, const std::vector<rig::Triggered>& triggers,
                            const camera::Frame& first_frame) const {
  Observation o;
  o.index = position.index;
  o.pass = position.pass;
  o.point = board_ ? "board" : plan_.passes[static_cast<size_t>(position.pass)].point_id;
  o.kind = position.kind;
  o.commanded_psi_deg = position.psi_deg;
  o.commanded_phi_deg = position.phi_deg;
  // The mean of the latched counts, in degrees (a mean keeps its fraction).
  int64_t cpsi = 0, cphi = 0;
  for (const rig::Triggered& t : triggers) {
    cpsi += t.counts[rig::kPsi];
    cphi += t.counts[rig::kPhi];
  }
  const double n = static_cast<double>(triggers.size());
  o.latched_psi_counts = static_cast<int32_t>(std::llround(static_cast<double>(cpsi) / n));
  o.latched_phi_counts = static_cast<int32_t>(std::llround(static_cast<double>(cphi) / n));
  o.psi_deg = rig_->counts_to_deg(rig::kPsi, static_cast<double>(cpsi) / n);
  o.phi_deg = rig_->counts_to_deg(rig::kPhi, static_cast<double>(cphi) / n);
  o.exposures = static_cast<int>(triggers.size());
  o.trigger_count = triggers.front().trigger_count;
  o.mcu_ticks = triggers.front().timestamp_ticks;
  o.settle_ms = 1000.0 * triggers.front().settle_time_s;
  o.frame_id = first_frame.frame_id;
  o.camera_timestamp_ns = first_frame.camera_timestamp_ns;
  o.host_timestamp_ns = static_cast<uint64_t>(first_frame.host_timestamp_ns);
  o.exposure_us = exposure_us_;
  return o;
}

// A board plan's position: the whole sensor, one trigger, the board's corners. A view without
// the board (it left the field, or the detector refused it) is journaled with the reason: it is
// a fact about that position, not a fault to retry.
Observation Session::measure_board_view(const PlannedPosition& position) {
  configure_roi(std::nullopt);
  const rig::Triggered trigger = move_to(position);
  const camera::Frame frame = await_frame(trigger.trigger_count, kBoardFrameTimeout);
  if (plan_.keep_frames) keep_frame(position, frame);
  const chessboard::Detection detection = chessboard::detect_board(frame.image, *board_);
  Observation o = record(position, {trigger}, frame);
  o.board_status = detection.ok ? "ok" : detection.reason;
  if (detection.ok) {
    for (const chessboard::DetectedCorner& c : detection.corners) {
      o.corners.push_back({c.id, c.position.x + roi_.x, c.position.y + roi_.y, c.sigma});
    }
  } else {
    log("position " + std::to_string(position.index) + ": no board view (" + detection.reason + ")");
  }
  return o;
}

// frames/<index>.png: the ROI as the camera delivered it, named by its sensor offset so that
// offline reprocessing (goniocal spot) can put the centre back on the sensor.
void Session::keep_frame(const PlannedPosition& position, const camera::Frame& frame) {
  const std::string png = imageio::encode_png(frame.image);
  const auto dir = options_.directory / "frames";
  io::create_directories_durably(dir);
  char name[96];
  std::snprintf(name, sizeof name, "%05d_x%d_y%d.png", position.index, roi_.x, roi_.y);
  io::write_file_atomically(dir / name, png);
}

}  // namespace goniocal::acquisition
