// Solving what a run directory holds: the journal's observations (drift-corrected when the plan
// asks), the paper model and, with two or more distances, the full one; or Zhang's calibration
// of a board plan's views. Writes observations.csv, RESULT.json (+ RESULT-paper.json), the
// exports and the report. Used at the end of a run and by `goniocal solve RUN_DIR`.
#pragma once

#include <filesystem>
#include <functional>
#include <string>

#include "acquisition/journal.h"
#include "acquisition/plan.h"

namespace goniocal::acquisition {

// Returns the path of RESULT.json. `log` takes plain lines for the person (stderr when empty).
std::filesystem::path solve_run_directory(const std::filesystem::path& directory, const Plan& plan,
                                          const std::function<void(const std::string&)>& log);

// The largest distance of a zero-position spot from the first one of its pass, pixels: the
// drift of camera, table or LED over the run.
double max_zero_drift_px(const JournalContents& journal);

}  // namespace goniocal::acquisition
