// What an unattended run does: the grid of table angles, its order, the reference LEDs as
// separate passes, exposures per position and the zero-position revisits that measure drift.
// The plan is data (plan.json in the run directory); positions() expands it deterministically,
// so a resumed run enumerates exactly the positions the first one did.
#pragma once

#include <optional>
#include <string>
#include <vector>

namespace goniocal::acquisition {

struct AxisRange {
  double from_deg = -12.0;
  double to_deg = 12.0;
  double step_deg = 1.0;

  std::vector<double> values() const;  // from, from+step, ..., to (inclusive within 1e-9)
};

// One reference LED at a measured distance; each is a pass over the whole grid.
struct Pass {
  std::string point_id = "0";
  double distance_m = 3.75;
  double distance_sigma_m = 0.005;
  std::string prompt;  // shown before the pass when a person must switch the LED; empty: none
};

struct Plan {
  AxisRange psi;  // outer axis, horizontal
  AxisRange phi;  // inner axis, vertical
  bool serpentine = true;  // reverse phi on every other psi row: no long return moves
  std::vector<Pass> passes = {Pass{}};
  int exposures_per_position = 1;
  int revisit_zero_every = 50;  // 0: never (and always for a board plan: no spot to drift)
  bool correct_drift = false;   // subtract the interpolated zero-position drift before solving
  bool keep_frames = false;     // store each frame's ROI in the run directory
  // A board plan: the table turns the camera in front of a chessboard instead of an LED (the
  // board spec as for `goniocal chessboard detect --board`, e.g. "improved"); each position is a
  // view of the board, and the run ends with Zhang's calibration. "" = an LED plan.
  std::string board;
  double exposure_us = 2000;
  double peak_target = 0.6;  // exposure control aims the spot's peak at this fraction of full scale

  // Camera model inputs to the solver (the person knows the lens and the sensor).
  int image_width = 2048;
  int image_height = 2048;
  double pixel_pitch_um = 5.5;
  double focal_mm = 25.0;
};

enum class PositionKind { grid, zero_revisit };

struct PlannedPosition {
  int index = 0;  // 0-based order in the run; the journal's key
  int pass = 0;
  PositionKind kind = PositionKind::grid;
  double psi_deg = 0;
  double phi_deg = 0;
};

std::vector<PlannedPosition> positions(const Plan& plan);

// plan.json <-> Plan. Unknown keys and out-of-range values are errors naming the key and the
// file: a typo must not silently become a default for a whole night.
Plan parse_plan(const std::string& json_text, const std::string& source);
Plan load_plan(const std::string& path);
std::string plan_to_json(const Plan& plan);

// What a dry run prints: the positions, the estimated duration on a real table, and the
// uncertainty the plan can give (its grid simulated at the published centroid noise and solved).
std::string describe_plan(const Plan& plan);

}  // namespace goniocal::acquisition
