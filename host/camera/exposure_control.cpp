#include "camera/exposure_control.h"

#include <algorithm>
#include <cmath>

#include "io/error.h"

namespace goniocal::camera {

ExposureStep next_exposure(double current_us, const vision::SpotResult& spot, int full_scale,
                           const ExposureOptions& options) {
  double factor;
  ExposureStep step;
  if (spot.flags & vision::spot_saturated) {
    factor = 1.0 / 4.0;  // the true peak is unknown: back off hard, then approach from below
  } else if (spot.flags & vision::spot_none) {
    factor = 4.0;        // too faint to see: open up
  } else {
    // Signal scales with exposure; the background's dark offset does not (counted as fixed).
    const double target_signal = options.target_fraction * full_scale - spot.background;
    const double level = (spot.background + spot.peak) / full_scale;
    if (std::abs(level - options.target_fraction) <= options.tolerance) {
      step.exposure_us = current_us;
      step.settled = true;
      return step;
    }
    factor = target_signal > 0.0 && spot.peak > 0.0 ? target_signal / spot.peak : 0.25;
  }
  factor = std::clamp(factor, 1.0 / options.max_factor, options.max_factor);
  const double wanted = current_us * factor;
  step.exposure_us = std::clamp(wanted, options.min_us, options.max_us);
  step.at_limit = step.exposure_us != wanted || step.exposure_us == current_us;
  return step;
}

ExposureOutcome settle_exposure(Camera& camera, TriggerMode trigger, double start_us,
                                const vision::SpotOptions& spot_options, const ExposureOptions& options,
                                std::chrono::milliseconds frame_timeout) {
  ExposureOutcome outcome;
  outcome.exposure_us = start_us;
  camera.set_exposure(start_us);
  for (outcome.steps = 1; outcome.steps <= options.max_steps; ++outcome.steps) {
    if (trigger == TriggerMode::software) camera.software_trigger();
    std::optional<Frame> frame = camera.next_frame(frame_timeout);
    // In free-run the first frame after a change may have been exposed before it: skip one.
    if (frame && trigger == TriggerMode::free_run && outcome.steps > 1) frame = camera.next_frame(frame_timeout);
    if (!frame)
      throw Error(ErrorKind::device, "exposure control: no frame within " + std::to_string(frame_timeout.count()) +
                                         " ms at " + std::to_string(outcome.exposure_us) + " us");
    vision::SpotOptions spot = spot_options;
    if (!spot.full_scale) spot.full_scale = frame->full_scale();
    outcome.last = vision::find_spot(frame->image, spot);
    const ExposureStep step = next_exposure(outcome.exposure_us, outcome.last, spot.full_scale, options);
    if (step.settled) {
      outcome.settled = true;
      return outcome;
    }
    if (step.at_limit && step.exposure_us == outcome.exposure_us)
      throw Error(ErrorKind::bad_input, "exposure control: the spot cannot reach " +
                                            std::to_string(options.target_fraction) + " of full scale within " +
                                            std::to_string(options.min_us) + ".." + std::to_string(options.max_us) + " us");
    outcome.exposure_us = step.exposure_us;
    camera.set_exposure(outcome.exposure_us);
  }
  return outcome;
}

}  // namespace goniocal::camera
