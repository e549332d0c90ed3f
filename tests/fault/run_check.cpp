#include "run_check.h"

#include <cmath>
#include <map>
#include <nlohmann/json.hpp>

#include "acquisition/journal.h"
#include "acquisition/plan.h"
#include "calib/result.h"
#include "calib/rotary_solver.h"
#include "io/error.h"

namespace goniocal::fault {

RunCheck check_run(const std::filesystem::path& run_directory, const std::filesystem::path& truth_path,
                   double tolerance_px) {
  RunCheck check;
  const acquisition::Plan plan = acquisition::load_plan((run_directory / "plan.json").string());
  std::map<int, int> seen;  // planned index -> times journaled
  for (const auto& p : acquisition::positions(plan)) seen[p.index] = 0;
  check.planned = seen.size();
  // read_journal refuses a position recorded twice; the count below says so too, should it not.
  const acquisition::JournalContents journal = acquisition::read_journal(run_directory / "journal");
  const calib::CalibrationResult truth = calib::read_result_json(truth_path.string());
  check.journaled = journal.observations.size();
  for (const auto& o : journal.observations) {
    auto it = seen.find(o.index);
    if (it == seen.end()) {
      check.unplanned++;
      check.problems.push_back("position " + std::to_string(o.index) + " is not in the plan");
      continue;
    }
    if (++it->second == 2) {
      check.duplicated++;
      check.problems.push_back("position " + std::to_string(o.index) + " journaled twice");
    }
    // The LED the pass lit, by its id; a plan that names none measured the scene's first.
    std::string point = truth.points.front().id;
    for (const auto& p : truth.points) {
      if (p.id == o.point) point = p.id;
    }
    const calib::Observation at{point, o.psi_deg, o.phi_deg, 0, 0, 0};
    double uv[2];
    if (!calib::predict_observation(truth, at, uv)) {
      check.mismatched++;
      check.problems.push_back("position " + std::to_string(o.index) + ": the truth does not see the LED there");
      continue;
    }
    const double d = std::hypot(o.u - uv[0], o.v - uv[1]);
    check.worst_px = std::max(check.worst_px, d);
    if (d > tolerance_px) {
      check.mismatched++;
      char line[160];
      std::snprintf(line, sizeof line, "position %d: spot %.3f px from the truth at its latched angles", o.index, d);
      check.problems.emplace_back(line);
    }
  }
  for (const auto& [index, times] : seen) {
    if (times == 0) {
      check.missing++;
      check.problems.push_back("position " + std::to_string(index) + " missing");
    }
  }
  for (const auto& n : journal.notes) {
    check.resumes += n.kind == "resume";
    check.faults += n.kind == "fault";
  }
  return check;
}

std::string to_json(const RunCheck& c) {
  const nlohmann::json j = {{"planned", c.planned},       {"journaled", c.journaled}, {"missing", c.missing},
                            {"duplicated", c.duplicated}, {"unplanned", c.unplanned}, {"mismatched", c.mismatched},
                            {"worst_px", c.worst_px},     {"resumes", c.resumes},     {"faults", c.faults},
                            {"problems", c.problems},     {"ok", c.ok()}};
  return j.dump(2);
}

}  // namespace goniocal::fault
