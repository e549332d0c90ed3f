// Checks a finished run directory against the emulated rig's ground truth: every planned
// position journaled exactly once, none lost, and every spot where the ground-truth camera puts
// the LED at the angles journaled with it (so no spot is paired with another position's angles).
// Used by the fault tests and by tools/soak (through goniocal-run-check).
#pragma once

#include <filesystem>
#include <string>
#include <vector>

namespace goniocal::fault {

struct RunCheck {
  size_t planned = 0;     // positions the plan holds
  size_t journaled = 0;   // observations in the journal
  size_t missing = 0;     // planned positions with no observation
  size_t duplicated = 0;  // positions journaled more than once
  size_t unplanned = 0;   // observations of an index the plan does not hold
  size_t mismatched = 0;  // spots farther than `tolerance_px` from the truth at their angles
  double worst_px = 0;    // largest spot-to-truth distance
  size_t resumes = 0;     // "resume" notes in the journal
  size_t faults = 0;      // "fault" notes (stops for a person)
  std::vector<std::string> problems;  // one line per position that failed a check
  bool ok() const { return missing == 0 && duplicated == 0 && unplanned == 0 && mismatched == 0 && journaled > 0; }
};

// `truth` is the emulated rig's --truth-out RESULT.json. One grid step is hundreds of pixels and
// a centroid is good to ~0.05 px, so 0.3 px tells a right pairing from a wrong one.
RunCheck check_run(const std::filesystem::path& run_directory, const std::filesystem::path& truth,
                   double tolerance_px = 0.3);

// The check as one JSON object (the fields above).
std::string to_json(const RunCheck& check);

}  // namespace goniocal::fault
