// The product's main job end to end: goniocal run against the emulated rig (real firmware core
// on the simulated table, real protocol over a pty, real Aravis with the fake GigE camera in
// hardware-trigger mode), solved and compared with the emulator's ground truth.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "acquisition/journal.h"
#include "acquisition/plan.h"
#include "acquisition/solve_run.h"
#include "calib/result.h"
#include "calib/rotary_solver.h"
#include "calib/simulate.h"
#include "chessboard/detect.h"
#include "emulated_rig.h"

namespace goniocal {
namespace {

using namespace std::chrono_literals;
using testing::run_command;
using testing::TempDir;

const std::vector<std::string> kGrid = {"--psi", "-10", "10", "2", "--phi", "-10", "10", "2"};  // 121 positions

std::vector<std::string> with(std::vector<std::string> a, const std::vector<std::string>& b) {
  a.insert(a.end(), b.begin(), b.end());
  return a;
}

// run_stats.json's host time per position (TRIGGERED received -> journal line synced): one time
// per position measured, ordered statistics (what they are is for docs/BENCHMARKS.md, not a test).
void expect_host_times(const nlohmann::json& session, size_t measured) {
  ASSERT_TRUE(session.contains("host_ms_per_position")) << session.dump();
  const nlohmann::json& t = session["host_ms_per_position"];
  EXPECT_EQ(t["count"].get<size_t>(), measured);
  EXPECT_GT(t["median"].get<double>(), 0.0);
  EXPECT_LE(t["median"].get<double>(), t["p99"].get<double>());
  EXPECT_LE(t["p99"].get<double>(), t["max"].get<double>());
}

// --log-json's output: every line one JSON object with "event", "utc" and "t_s".
std::vector<nlohmann::json> events_in(const std::string& text) {
  std::vector<nlohmann::json> events;
  std::istringstream lines(text);
  for (std::string line; std::getline(lines, line);) {
    nlohmann::json e = nlohmann::json::parse(line, nullptr, false);
    EXPECT_TRUE(e.is_object() && e.contains("event") && e.contains("utc") && e.contains("t_s")) << "not an event: " << line;
    if (e.is_object()) events.push_back(std::move(e));
  }
  return events;
}

std::vector<nlohmann::json> events_in(const std::filesystem::path& file) {
  std::ifstream in(file);
  std::stringstream text;
  text << in.rdbuf();
  return events_in(text.str());
}

std::vector<nlohmann::json> only(const std::vector<nlohmann::json>& events, const std::string& name) {
  std::vector<nlohmann::json> picked;
  for (const auto& e : events) {
    if (e["event"] == name) picked.push_back(e);
  }
  return picked;
}

// The published experiment as a user runs it: the default plan (-12..12 deg in 1-degree steps on
// both axes, serpentine, zero revisits), every frame kept.
TEST(RunEndToEnd, AGridIsMeasuredSolvedAndMatchesTheGroundTruth) {
  TempDir dir;
  testing::EmulatedRigProcess rig(dir);
  const std::string run_dir = (dir / "run").string();
  std::ofstream(dir / "plan.json") << R"({"keep_frames": true})";
  auto r = run_command(with(rig.run_args(run_dir), {(dir / "plan.json").string()}), 900s);
  ASSERT_EQ(r.exit_code, 0) << r.out << r.err;

  const calib::CalibrationResult ours = calib::read_result_json(dir / "run" / "RESULT.json");
  const calib::CalibrationResult truth = calib::read_result_json(rig.truth);
  EXPECT_EQ(ours.n_observations, 625u);
  size_t checked = 0;
  for (size_t k = 0; k < ours.intrinsics.size(); ++k) {
    const std::string name(model::kIntrinsicNames[k]);
    if (std::find(ours.held.begin(), ours.held.end(), name) != ours.held.end()) continue;  // b1: degenerate, held
    ASSERT_TRUE(std::isfinite(ours.std[k]) && ours.std[k] > 0) << name;
    EXPECT_LT(std::abs(ours.intrinsics[k] - truth.intrinsics[k]), 3 * ours.std[k])
        << name << ": " << ours.intrinsics[k] << " vs truth " << truth.intrinsics[k] << " sigma " << ours.std[k];
    ++checked;
  }
  EXPECT_GE(checked, 10u) << "ax ay u0 v0 k1 k2 k3 p1 p2 b2 at least";

  // The reported sigma is what a simulation of the same grid at the same centroid noise predicts.
  calib::SimulationConfig sim;
  sim.psi = {-12, 12, 1};
  sim.phi = {-12, 12, 1};
  sim.noise_px = std::sqrt((ours.rms_u_px * ours.rms_u_px + ours.rms_v_px * ours.rms_v_px) / 2);
  const calib::Simulation simulated = calib::simulate(sim);
  calib::ObservationSet set{"simulated", simulated.observations};
  const calib::CalibrationResult predicted = calib::solve_rotary(set, sim.camera, calib::SolveOptions{});
  const size_t ax = static_cast<size_t>(model::Intrinsic::ax);
  EXPECT_GT(ours.std[ax] / predicted.std[ax], 0.5);
  EXPECT_LT(ours.std[ax] / predicted.std[ax], 2.0);

  // Latched, not commanded, angles were journaled: they differ by the settle window at most.
  const acquisition::JournalContents journal = acquisition::read_journal(dir / "run" / "journal");
  bool any_difference = false;
  for (const auto& o : journal.observations) {
    EXPECT_LT(std::abs(o.psi_deg - o.commanded_psi_deg), 0.01);
    any_difference |= o.psi_deg != o.commanded_psi_deg;
  }
  EXPECT_TRUE(any_difference) << "every latched angle equals its command: commanded angles were journaled";
  // Kept frames reproduce the journaled centre offline.
  size_t frames = 0;
  for (const auto& entry : std::filesystem::directory_iterator(dir / "run" / "frames")) frames += entry.is_regular_file();
  EXPECT_EQ(frames, journal.observations.size());
  const auto& last = journal.observations.back();
  std::filesystem::path kept;
  for (const auto& entry : std::filesystem::directory_iterator(dir / "run" / "frames")) {
    if (entry.path().filename().string().rfind(std::to_string(100000 + last.index).substr(1), 0) == 0) kept = entry.path();
  }
  ASSERT_FALSE(kept.empty());
  int x0 = 0, y0 = 0;
  ASSERT_EQ(std::sscanf(kept.filename().c_str(), "%*d_x%d_y%d.png", &x0, &y0), 2) << kept;
  auto spot = run_command({GONIOCAL_CLI, "spot", kept.string(), "--json"}, 60s);
  ASSERT_EQ(spot.exit_code, 0) << spot.err;
  const auto measured = nlohmann::json::parse(spot.out)[0];
  EXPECT_NEAR(measured["u"].get<double>() + x0, last.u, 1e-6);
  EXPECT_NEAR(measured["v"].get<double>() + y0, last.v, 1e-6);

  for (const char* file : {"RESULT-paper.json", "camera.yaml", "camera.cameramodel", "observations.csv",
                           "report/report.md", "plan.json", "rig.json", "camera.json", "run_stats.json"}) {
    EXPECT_TRUE(std::filesystem::exists(dir / "run" / file)) << file;
  }
  // What the session went through, for the person reading it in the morning.
  std::ifstream stats_file(dir / "run" / "run_stats.json");
  const nlohmann::json stats = nlohmann::json::parse(stats_file);
  ASSERT_EQ(stats["sessions"].size(), 1u);
  const nlohmann::json& session = stats["sessions"][0];
  EXPECT_EQ(session["ended"], "completed");
  EXPECT_EQ(session["positions_measured"].get<size_t>(), journal.observations.size());
  EXPECT_EQ(session["positions_planned"].get<size_t>(), journal.observations.size());
  EXPECT_GE(session["camera"]["frames"].get<size_t>(), journal.observations.size());
  EXPECT_GT(session["link"]["frames_received"].get<size_t>(), journal.observations.size());
  expect_host_times(session, journal.observations.size());
}

// Beyond the published method: two LEDs at measured distances as two passes of one run, the
// camera's centre 5 mm in front of the table's rotation centre. The full model finds t_RC and
// the focal length; the published model's focal length is biased by about a*t_z/d.
TEST(RunEndToEnd, TwoLedsAtTwoDistancesMakeTheCameraOffsetObservable) {
  TempDir dir;
  std::ofstream(dir / "scene.json") << R"({"t_rc_mm": [0.3, -0.2, 5.0],
      "points": [{"id": "near", "distance_m": 2.5, "direction": [0.002, -0.001, 1]},
                 {"id": "far", "distance_m": 5.0, "direction": [-0.003, 0.002, 1]}]})";
  std::ofstream(dir / "plan.json") << R"({"psi": {"from_deg": -10, "to_deg": 10, "step_deg": 2},
      "phi": {"from_deg": -10, "to_deg": 10, "step_deg": 2}, "revisit_zero_every": 0,
      "passes": [{"point": "near", "distance_m": 2.5, "distance_sigma_m": 0.001, "prompt": "switch on the near LED"},
                 {"point": "far", "distance_m": 5.0, "distance_sigma_m": 0.001, "prompt": "switch on the far LED"}]})";
  testing::EmulatedRigProcess rig(dir, {"--scene", (dir / "scene.json").string()});
  auto args = with(rig.run_args((dir / "run").string()), {(dir / "plan.json").string()});
  // A pass prompt with nobody at a terminal is refused before anything moves...
  auto refused = run_command(args, 60s);
  EXPECT_EQ(refused.exit_code, 2) << refused.err;
  EXPECT_NE(refused.err.find("--on-pass"), std::string::npos) << refused.err;
  // ...and a relay (here: the emulator's control socket) switches the LEDs instead.
  args.push_back("--on-pass");
  args.push_back("echo 'led {point}' | socat - UNIX-CONNECT:" + (dir / "control").string() + " > /dev/null");
  args.insert(args.end(), {"--log-json", (dir / "events.jsonl").string()});
  auto r = run_command(args, 600s);
  ASSERT_EQ(r.exit_code, 0) << r.out << r.err;
  // The event log names each pass before its positions.
  const std::vector<nlohmann::json> events = events_in(dir / "events.jsonl");
  const std::vector<nlohmann::json> passes = only(events, "pass");
  ASSERT_EQ(passes.size(), 2u);
  EXPECT_EQ(passes[0]["point"], "near");
  EXPECT_EQ(passes[1]["point"], "far");
  EXPECT_EQ(passes[1]["distance_m"].get<double>(), 5.0);
  int pass = -1;
  for (const auto& e : events) {
    if (e["event"] == "pass") pass = e["pass"].get<int>();
    if (e["event"] == "position") {
      EXPECT_EQ(e["pass"].get<int>(), pass) << e.dump();
    }
  }
  EXPECT_EQ(only(events, "position").size(), 2 * 121u);

  const calib::CalibrationResult full = calib::read_result_json(dir / "run" / "RESULT.json");
  const calib::CalibrationResult paper = calib::read_result_json(dir / "run" / "RESULT-paper.json");
  const calib::CalibrationResult truth = calib::read_result_json(rig.truth);
  EXPECT_EQ(full.model, "full");
  ASSERT_TRUE(full.t_rc_mm && full.t_rc_std_mm);
  EXPECT_LT(std::abs((*full.t_rc_mm)[2] - 5.0), 3 * (*full.t_rc_std_mm)[2] + 0.05) << (*full.t_rc_mm)[2];
  const size_t ax = static_cast<size_t>(model::Intrinsic::ax);
  EXPECT_LT(std::abs(full.intrinsics[ax] - truth.intrinsics[ax]), 3 * full.std[ax]);
  EXPECT_GT(std::abs(paper.intrinsics[ax] - truth.intrinsics[ax]), 3 * paper.std[ax])
      << "ignoring a 5 mm offset must bias the published model's focal length";
}

// A night's thermal drift: the emulated spot wanders at a constant rate in (virtual) time. The
// zero revisits see it, and the drift correction takes it out before the solve; the same journal
// solved without the correction fits markedly worse.
TEST(RunEndToEnd, ZeroRevisitsMeasureTheDriftAndTheCorrectionRemovesIt) {
  TempDir dir;
  std::ofstream(dir / "scene.json") << R"({"drift_px_per_hour": [80, 40]})";
  std::ofstream(dir / "plan.json") << R"({"psi": {"from_deg": -9, "to_deg": 9, "step_deg": 3},
      "phi": {"from_deg": -9, "to_deg": 9, "step_deg": 3}, "revisit_zero_every": 6, "correct_drift": true})";
  testing::EmulatedRigProcess rig(dir, {"--scene", (dir / "scene.json").string()});
  auto r = run_command(with(rig.run_args((dir / "run").string()), {(dir / "plan.json").string()}), 600s);
  ASSERT_EQ(r.exit_code, 0) << r.out << r.err;

  // The zero revisits move along the drift's direction, away from the first one.
  const acquisition::JournalContents journal = acquisition::read_journal(dir / "run" / "journal");
  std::vector<const acquisition::Observation*> zeros;
  for (const auto& o : journal.observations) {
    if (o.kind == acquisition::PositionKind::zero_revisit) zeros.push_back(&o);
  }
  ASSERT_GE(zeros.size(), 8u);
  const double du = zeros.back()->u - zeros.front()->u, dv = zeros.back()->v - zeros.front()->v;
  EXPECT_GT(std::hypot(du, dv), 0.5) << "the drift did not show in the zero revisits";
  EXPECT_NEAR(dv / du, 0.5, 0.1) << "drift direction (" << du << ", " << dv << ")";
  for (size_t k = 1; k < zeros.size(); ++k) {
    EXPECT_GE(zeros[k]->u - zeros[k - 1]->u, -0.1) << "zero revisit " << k << " went back against the drift";
  }
  EXPECT_NE(r.err.find("(corrected)"), std::string::npos) << r.err;

  const calib::CalibrationResult corrected = calib::read_result_json(dir / "run" / "RESULT.json");
  const calib::CalibrationResult truth = calib::read_result_json(rig.truth);
  for (const char* name : {"ax", "ay", "u0", "v0"}) {
    const size_t k = static_cast<size_t>(*model::intrinsic_index(name));
    EXPECT_LT(std::abs(corrected.intrinsics[k] - truth.intrinsics[k]), 3 * corrected.std[k])
        << name << ": " << corrected.intrinsics[k] << " vs truth " << truth.intrinsics[k] << " sigma " << corrected.std[k];
  }

  // The same journal without the correction.
  const auto uncorrected_dir = dir / "uncorrected";
  std::filesystem::create_directories(uncorrected_dir);
  std::filesystem::copy_file(dir / "run" / "journal", uncorrected_dir / "journal");
  acquisition::Plan plan = acquisition::load_plan((dir / "run" / "plan.json").string());
  plan.correct_drift = false;
  acquisition::solve_run_directory(uncorrected_dir, plan, [](const std::string&) {});
  const calib::CalibrationResult uncorrected = calib::read_result_json(uncorrected_dir / "RESULT.json");
  const double rms_corrected = std::hypot(corrected.rms_u_px, corrected.rms_v_px);
  const double rms_uncorrected = std::hypot(uncorrected.rms_u_px, uncorrected.rms_v_px);
  std::printf("drift over the run (%.3f, %.3f) px; residual RMS %.4f px corrected, %.4f px uncorrected\n", du, dv,
              rms_corrected, rms_uncorrected);
  EXPECT_GT(rms_uncorrected, 2 * rms_corrected);
}

// The second method on the same rig: the improved chessboard stands in front of the table, which
// turns the camera to put the board at many places in the field; each position is a view, and
// the run ends with Zhang's calibration on goniocal's camera model.
TEST(RunEndToEnd, ABoardPlanTakesTheViewsItselfAndCalibratesByZhang) {
  TempDir dir;
  std::ofstream(dir / "scene.json") << R"({"board": {"spec": "improved", "distance_m": 2.0, "rotation_deg": [20, -15, 10]}})";
  std::ofstream(dir / "plan.json") << R"({"board": "improved", "psi": {"from_deg": -6, "to_deg": 6, "step_deg": 3},
      "phi": {"from_deg": -6, "to_deg": 6, "step_deg": 3}})";
  testing::EmulatedRigProcess rig(dir, {"--scene", (dir / "scene.json").string()});
  auto r = run_command(with(rig.run_args((dir / "run").string()), {(dir / "plan.json").string()}), 600s);
  ASSERT_EQ(r.exit_code, 0) << r.out << r.err;

  const acquisition::JournalContents journal = acquisition::read_journal(dir / "run" / "journal");
  ASSERT_EQ(journal.observations.size(), 25u);
  const calib::CalibrationResult truth = calib::read_result_json(rig.truth);
  chessboard::BoardSpec board = chessboard::parse_board_spec("improved");
  size_t views = 0;
  for (const auto& o : journal.observations) {
    if (o.board_status != "ok") continue;
    ++views;
    EXPECT_EQ(o.corners.size(), static_cast<size_t>(board.corner_count())) << "position " << o.index;
  }
  EXPECT_GE(views, 20u) << "the board left the field at too many positions";

  const calib::CalibrationResult ours = calib::read_result_json(dir / "run" / "RESULT.json");
  for (const char* name : {"ax", "ay", "u0", "v0", "k1"}) {
    const size_t k = static_cast<size_t>(*model::intrinsic_index(name));
    ASSERT_TRUE(std::isfinite(ours.std[k]) && ours.std[k] > 0) << name;
    EXPECT_LT(std::abs(ours.intrinsics[k] - truth.intrinsics[k]), 3 * ours.std[k])
        << name << ": " << ours.intrinsics[k] << " vs truth " << truth.intrinsics[k] << " sigma " << ours.std[k];
  }
  for (const char* file : {"camera.yaml", "camera.cameramodel", "report/report.md", "run_stats.json"}) {
    EXPECT_TRUE(std::filesystem::exists(dir / "run" / file)) << file;
  }
}

TEST(RunEndToEnd, ADryRunPrintsThePlanAndMovesNothing) {
  auto r = run_command({GONIOCAL_CLI, "run", "--dry-run"}, 60s);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("639 positions (625 grid, 14 zero revisits)"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("estimated duration"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("expected uncertainty at 0.060 px centroid noise: ax 0.1"), std::string::npos) << r.out;
}

TEST(RunEndToEnd, ARigFaultStopsTheRunWithInstructionsAndKeepsTheJournal) {
  TempDir dir;
  testing::EmulatedRigProcess rig(dir, {"--inject-at", "20", "estop on"});  // virtual time: mid-grid at any speed
  // --log-json -: stdout carries the events alone (the plan and the rest go to stderr).
  auto r = run_command(with(rig.run_args((dir / "run").string()), with(kGrid, {"--log-json", "-"})), 600s);
  EXPECT_EQ(r.exit_code, 7) << r.out << r.err;
  EXPECT_NE(r.err.find("--resume"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("positions"), std::string::npos) << "the plan goes to stderr: " << r.err;
  const acquisition::JournalContents journal = acquisition::read_journal(dir / "run" / "journal");
  const std::vector<nlohmann::json> events = events_in(r.out);
  ASSERT_GE(events.size(), 3u) << r.out;
  EXPECT_EQ(events.front()["event"], "start");
  EXPECT_EQ(only(events, "position").size(), journal.observations.size());
  ASSERT_EQ(only(events, "fault").size(), 1u) << r.out;
  EXPECT_NE(only(events, "fault")[0]["what"].get<std::string>().find("emergency stop"), std::string::npos) << r.out;
  const nlohmann::json& end = events.back();
  EXPECT_EQ(end["event"], "end");
  EXPECT_EQ(end["ended"], "stopped");
  EXPECT_EQ(end["exit_code"], 7);
  EXPECT_NE(end["reason"].get<std::string>().find("--resume"), std::string::npos);
  EXPECT_NE(end["reason"].get<std::string>().find("--log-json -"), std::string::npos) << "the resume command keeps the log";
  ASSERT_FALSE(journal.notes.empty());
  EXPECT_EQ(journal.notes.back().kind, "fault");
  std::ifstream stats_file(dir / "run" / "run_stats.json");
  const nlohmann::json stats = nlohmann::json::parse(stats_file);
  ASSERT_EQ(stats["sessions"].size(), 1u);
  EXPECT_EQ(stats["sessions"][0]["ended"], "stopped");
  EXPECT_NE(stats["sessions"][0]["reason"].get<std::string>().find("--resume"), std::string::npos);
  EXPECT_EQ(stats["sessions"][0]["positions_measured"].get<size_t>(), journal.observations.size());
  expect_host_times(stats["sessions"][0], journal.observations.size());
}

// --log-json FILE for other tools: a camera that drops frames costs retries, each one an event
// naming the position, its attempt and cause, between the position events; the last event says
// how the run ended. A resumed run appends to the same log.
TEST(RunEndToEnd, TheEventLogHasEveryPositionRetryAndTheEnd) {
  TempDir dir;
  testing::EmulatedRigProcess rig(dir, {"--camera-drop", "0.1", "--seed", "11"});
  const auto log = dir / "events.jsonl";
  const std::vector<std::string> grid = {"--psi", "-4", "4", "4", "--phi", "-4", "4", "4", "--log-json", log.string()};
  auto r = run_command(with(rig.run_args((dir / "run").string()), grid), 600s);
  ASSERT_EQ(r.exit_code, 0) << r.out << r.err;
  const std::vector<nlohmann::json> events = events_in(log);
  const acquisition::JournalContents journal = acquisition::read_journal(dir / "run" / "journal");
  ASSERT_GE(events.size(), 3u);
  EXPECT_EQ(events.front()["event"], "start");
  EXPECT_EQ(events.front()["resumed"], false);
  const std::vector<nlohmann::json> positions = only(events, "position");
  ASSERT_EQ(positions.size(), journal.observations.size());
  for (size_t k = 0; k < positions.size(); ++k) {
    EXPECT_EQ(positions[k]["index"], journal.observations[k].index);
    EXPECT_EQ(positions[k]["u"].get<double>(), journal.observations[k].u);
    EXPECT_EQ(positions[k]["done"].get<size_t>(), k + 1);
    EXPECT_EQ(positions[k]["planned"].get<size_t>(), journal.observations.size());
  }
  const std::vector<nlohmann::json> retries = only(events, "retry");
  ASSERT_FALSE(retries.empty()) << "10 % dropped frames must have cost retries:\n" << r.err;
  for (const auto& e : retries) {
    EXPECT_GE(e["attempt"].get<int>(), 1);
    EXPECT_FALSE(e["cause"].get<std::string>().empty());
    // The position retried is measured after its retry.
    EXPECT_TRUE(std::any_of(positions.begin(), positions.end(), [&](const nlohmann::json& p) {
      return p["index"] == e["index"] && p["t_s"].get<double>() >= e["t_s"].get<double>();
    })) << e.dump();
  }
  const nlohmann::json& end = events.back();
  EXPECT_EQ(end["event"], "end");
  EXPECT_EQ(end["ended"], "completed");
  EXPECT_EQ(end["exit_code"], 0);
  EXPECT_EQ(end["positions_measured"].get<size_t>(), journal.observations.size());
  EXPECT_EQ(std::filesystem::path(end["result"].get<std::string>()), dir / "run" / "RESULT.json");
  size_t counted = 0;
  for (const auto& [cause, n] : end["retries"].items()) counted += n.get<size_t>();
  EXPECT_EQ(counted, retries.size());

  // A resume appends: its start says so, and its end keeps every position.
  auto again = run_command({GONIOCAL_CLI, "run", "--resume", (dir / "run").string(), "--port", rig.pty, "--camera",
                            rig.camera, "--no-progress", "--log-json", log.string()},
                           600s);
  ASSERT_EQ(again.exit_code, 0) << again.out << again.err;
  const std::vector<nlohmann::json> both = events_in(log);
  ASSERT_GT(both.size(), events.size());
  EXPECT_EQ(both[events.size()]["event"], "start");
  EXPECT_EQ(both[events.size()]["resumed"], true);
  EXPECT_EQ(both.back()["ended"], "completed");
  EXPECT_EQ(both.back()["positions_kept"].get<size_t>(), journal.observations.size());
  EXPECT_EQ(both.back()["positions_measured"], 0);
}

// A log that cannot be opened is refused before anything is created.
TEST(RunEndToEnd, AnEventLogThatCannotBeWrittenIsRefusedFirst) {
  TempDir dir;
  auto r = run_command({GONIOCAL_CLI, "run", "--dir", (dir / "run").string(), "--port", "/dev/null", "--camera",
                        "aravis:none", "--log-json", (dir / "no" / "such" / "events.jsonl").string()},
                       60s);
  EXPECT_EQ(r.exit_code, 9) << r.err;
  EXPECT_NE(r.err.find("--log-json"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("no/such/events.jsonl"), std::string::npos) << r.err;
  EXPECT_FALSE(std::filesystem::exists(dir / "run"));
}

// Wall-clock time: the E-stop comes during the run, or on a slow machine (a sanitizer build)
// before the run has started; either way the run stops for a person, where without the
// injection it would complete, and names the fault wherever it lands (during a move, between a
// move and its trigger: a refused TRIGGER, or before the first move).
TEST(RunEndToEnd, AWallClockInjectionOfTheRigEmulatorFiresToo) {
  TempDir dir;
  testing::EmulatedRigProcess rig(dir, {"--inject-after", "1.5", "estop on"});
  auto r = run_command(with(rig.run_args((dir / "run").string()), kGrid), 600s);
  EXPECT_EQ(r.exit_code, 7) << r.out << r.err;
  EXPECT_NE(r.err.find("emergency stop"), std::string::npos) << r.err;
}

}  // namespace
}  // namespace goniocal
