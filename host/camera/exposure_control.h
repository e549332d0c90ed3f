// Exposure control: brings the spot's brightest pixel near a target fraction of full scale and
// never lets it saturate. One step is a pure function (testable); settle_exposure() loops it
// against a running camera.
#pragma once

#include <chrono>

#include "camera/camera.h"
#include "vision/spot.h"

namespace goniocal::camera {

struct ExposureOptions {
  double target_fraction = 0.6;  // of full scale, for background + peak
  double tolerance = 0.08;       // settled when within this fraction of full scale of the target
  double min_us = 10.0, max_us = 2e6;
  double max_factor = 8.0;       // largest change in one step
  int max_steps = 12;
};

struct ExposureStep {
  double exposure_us = 0.0;  // what to set next
  bool settled = false;      // the current exposure already meets the target
  bool at_limit = false;     // the wanted exposure lies beyond min_us/max_us
};

ExposureStep next_exposure(double current_us, const vision::SpotResult& spot, int full_scale,
                           const ExposureOptions& options = {});

struct ExposureOutcome {
  double exposure_us = 0.0;
  vision::SpotResult last;  // the spot at the final exposure
  int steps = 0;
  bool settled = false;
};

// Adjusts a started camera until the spot is at the target (software-triggering each frame
// when `trigger` is software). Throws Error(device) when the camera stops delivering frames,
// naming the exposure, and Error(bad_input) when the target cannot be reached in range.
ExposureOutcome settle_exposure(Camera& camera, TriggerMode trigger, double start_us,
                                const vision::SpotOptions& spot_options, const ExposureOptions& options = {},
                                std::chrono::milliseconds frame_timeout = std::chrono::milliseconds(2000));

}  // namespace goniocal::camera
