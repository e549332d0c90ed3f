// Solving a run directory: see solve_run.h.
#include "acquisition/solve_run.h"

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <set>
#include <vector>

#include "calib/observations.h"
#include "calib/result.h"
#include "calib/rotary_solver.h"
#include "calib/writer.h"
#include "chessboard/calibrate.h"
#include "chessboard/detect.h"
#include "io/atomic_file.h"
#include "io/error.h"
#include "io/format.h"

namespace goniocal::acquisition {
namespace {

constexpr const char* kWhatToCheckRun =
    "the plan's image_width, image_height, pixel_pitch_um and focal_mm (plan.json), the table's axes (psi outer, phi "
    "inner) and the LED; the journal is intact: `goniocal solve RUN_DIR --keep-failed` writes the failed result";

// What every run leaves for the person and for other tools: RESULT.json, the OpenCV and mrcal
// exports and the report, through the one calibration writer.
std::filesystem::path write_run_result(const std::filesystem::path& directory, calib::CalibrationResult& result) {
  calib::CalibrationOutputs outputs{directory / "RESULT.json", directory / "camera.yaml",
                                    directory / "camera.cameramodel", directory / "report"};
  outputs.what_to_check = kWhatToCheckRun;
  return calib::write_calibration(result, outputs).result;
}

// The files a run's result comes from: its plan and its journal.
void add_run_inputs(calib::CalibrationResult& result, const std::filesystem::path& directory) {
  if (std::filesystem::exists(directory / "plan.json")) calib::add_input(result, "plan", directory / "plan.json");
  calib::add_input(result, "journal", directory / "journal");
}

// A board plan's end: Zhang's calibration on the journaled corners of every view that saw the
// board, written like any other result.
std::filesystem::path solve_board_views(const std::filesystem::path& directory, const Plan& plan,
                                        const JournalContents& journal,
                                        const std::function<void(const std::string&)>& log) {
  const chessboard::BoardSpec board = chessboard::parse_board_spec(plan.board);
  std::vector<chessboard::CalibrationView> views;
  std::vector<std::string> skipped;
  for (const Observation& o : journal.observations) {
    if (o.board_status != "ok") {
      skipped.push_back("position " + std::to_string(o.index) + ": " + o.board_status);
      continue;
    }
    chessboard::CalibrationView view;
    view.name = io::format("position-%05d", o.index);
    view.image_size = cv::Size(plan.image_width, plan.image_height);
    for (const BoardCorner& c : o.corners) view.corners.push_back({c.id, cv::Point2d(c.u, c.v), c.sigma});
    views.push_back(std::move(view));
  }
  log(io::format("board: %zu views with the board of %zu positions", views.size(), journal.observations.size()));
  chessboard::ZhangOptions options;
  options.pixel_pitch_um = plan.pixel_pitch_um;
  options.focal_mm = plan.focal_mm;
  chessboard::ZhangCalibration zhang;
  try {
    zhang = chessboard::calibrate_zhang(views, board, options);
  } catch (const Error& e) {
    throw Error(e.kind(), std::string(e.what()) + " (from the journal " + (directory / "journal").string() + ": " +
                              std::to_string(views.size()) + " views with the board, " +
                              std::to_string(skipped.size()) + " without)");
  }
  calib::CalibrationResult& result = zhang.result;
  for (const std::string& s : skipped) result.warnings.push_back("view skipped: " + s);
  for (const chessboard::ViewFit& v : zhang.views) {
    if (v.outlier) log(io::format("board: %s is an outlier view (RMS %.3f px), left out", v.name.c_str(), v.rms_px));
  }
  add_run_inputs(result, directory);
  return write_run_result(directory, result);
}

}  // namespace

double max_zero_drift_px(const JournalContents& journal) {
  std::map<int, std::pair<double, double>> first;
  double drift = 0;
  for (const Observation& o : journal.observations) {  // in journal order, which is measuring order
    if (o.kind != PositionKind::zero_revisit) continue;
    auto [it, inserted] = first.try_emplace(o.pass, o.u, o.v);
    drift = std::max(drift, std::hypot(o.u - it->second.first, o.v - it->second.second));
  }
  return drift;
}

std::filesystem::path solve_run_directory(const std::filesystem::path& directory, const Plan& plan,
                                          const std::function<void(const std::string&)>& log_line) {
  auto log = [&](const std::string& s) {
    if (log_line) log_line(s);
    else std::fprintf(stderr, "%s\n", s.c_str());
  };
  const JournalContents journal = read_journal(directory / "journal");
  if (!plan.board.empty()) return solve_board_views(directory, plan, journal, log);
  calib::ObservationSet set;
  set.source = (directory / "journal").string();
  // Zero revisits measure drift: the interpolated drift at each position, per pass.
  std::map<int, std::vector<std::pair<int, Eigen::Vector2d>>> zeros;
  for (const Observation& o : journal.observations) {
    if (o.kind == PositionKind::zero_revisit) zeros[o.pass].push_back({o.index, {o.u, o.v}});
  }
  for (auto& [pass, list] : zeros) std::sort(list.begin(), list.end(), [](auto& a, auto& b) { return a.first < b.first; });
  const double max_drift = max_zero_drift_px(journal);
  auto drift_at = [&](int pass, int index) -> Eigen::Vector2d {
    const auto it = zeros.find(pass);
    if (it == zeros.end() || it->second.empty()) return Eigen::Vector2d::Zero();
    const auto& list = it->second;
    const Eigen::Vector2d origin = list.front().second;
    for (size_t k = 1; k < list.size(); ++k) {
      if (list[k].first >= index) {
        const double t = static_cast<double>(index - list[k - 1].first) / (list[k].first - list[k - 1].first);
        return (1 - t) * (list[k - 1].second - origin) + t * (list[k].second - origin);
      }
    }
    return list.back().second - origin;
  };
  for (const Observation& o : journal.observations) {
    if (o.kind != PositionKind::grid) continue;
    calib::Observation c;
    c.point = o.point;
    c.psi_deg = o.psi_deg;
    c.phi_deg = o.phi_deg;
    c.u = o.u;
    c.v = o.v;
    if (plan.correct_drift) {
      const Eigen::Vector2d d = drift_at(o.pass, o.index);
      c.u -= d[0];
      c.v -= d[1];
    }
    set.observations.push_back(c);
  }
  log(io::format("drift: largest zero-position spot drift %.3f px (%s)", max_drift,
                 plan.correct_drift ? "corrected" : "not corrected"));
  io::write_file_atomically(directory / "observations.csv", calib::observations_to_csv(set.observations));

  calib::CameraSpec camera{plan.image_width, plan.image_height, plan.pixel_pitch_um, plan.focal_mm};
  calib::SolveOptions paper;
  calib::CalibrationResult result = calib::solve_rotary(set, camera, paper);
  std::set<double> distances;
  for (const Pass& p : plan.passes) distances.insert(p.distance_m);
  add_run_inputs(result, directory);
  calib::CalibrationOutputs paper_outputs{directory / "RESULT-paper.json"};
  paper_outputs.what_to_check = kWhatToCheckRun;
  if (distances.size() >= 2) {
    // The full model's solve below is the run's result; the paper model's is kept for comparison
    // even when it fails its checks (marked failed), and says so without ending the run.
    paper_outputs.keep_failed = true;
    try {
      calib::write_calibration(result, paper_outputs);
    } catch (const Error& e) {
      if (e.kind() != ErrorKind::solve_failed) throw;
      log(std::string("paper model: ") + e.what());
    }
  } else {
    calib::write_calibration(result, paper_outputs);
  }
  if (distances.size() >= 2) {
    calib::SolveOptions full;
    full.model = calib::ModelKind::full;
    for (const Pass& p : plan.passes) {
      full.distances.push_back(calib::parse_distance_prior(p.point_id + "=" + std::to_string(p.distance_m) + "+-" +
                                                           std::to_string(std::max(p.distance_sigma_m, 1e-6))));
    }
    result = calib::solve_rotary(set, camera, full);
    add_run_inputs(result, directory);
  }
  return write_run_result(directory, result);
}

}  // namespace goniocal::acquisition
