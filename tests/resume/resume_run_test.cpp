// Never lose a night: the host is killed with SIGKILL at random moments (some mid-write) and
// resumed; the journal ends with every position exactly once and the calibration agrees with an
// uninterrupted run.
#include <gtest/gtest.h>
#include <signal.h>

#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>
#include <random>
#include <thread>

#include "acquisition/journal.h"
#include "calib/result.h"
#include "emulated_rig.h"
#include "run_check.h"

namespace goniocal {
namespace {

using namespace std::chrono_literals;
using testing::ChildProcess;
using testing::run_command;
using testing::TempDir;

const std::vector<std::string> kGrid = {"--psi", "-8", "8", "2", "--phi", "-8", "8", "2"};  // 81 + 3 zero revisits

size_t journal_lines(const std::filesystem::path& p) {
  std::ifstream in(p);
  return static_cast<size_t>(std::count(std::istreambuf_iterator<char>(in), {}, '\n'));
}

TEST(ResumeAfterKill, EveryPositionExactlyOnceAndTheSameCalibration) {
  TempDir dir;
  testing::EmulatedRigProcess rig(dir);
  const std::string run_dir = (dir / "interrupted").string();
  auto args = rig.run_args(run_dir);
  args.insert(args.end(), kGrid.begin(), kGrid.end());
  // A resumed run takes its plan from the run directory, as the stop message says.
  auto resume_args = rig.run_args(run_dir);
  resume_args.push_back("--resume");
  std::mt19937 rng(2026);
  int kills = 0;
  for (size_t kill_after : {5u, 30u, 55u}) {
    const std::vector<std::string>& argv = kills > 0 ? resume_args : args;
    ChildProcess host(argv);
    const auto deadline = std::chrono::steady_clock::now() + 300s;
    while (journal_lines(dir / "interrupted" / "journal") < kill_after && std::chrono::steady_clock::now() < deadline &&
           !host.wait(0ms)) {
      std::this_thread::sleep_for(5ms);
    }
    // A random moment after that: mid-move, mid-frame or mid-write.
    std::this_thread::sleep_for(std::chrono::microseconds(std::uniform_int_distribution<int>(0, 300000)(rng)));
    ASSERT_FALSE(host.wait(0ms)) << "the run ended before it could be killed";
    host.kill(SIGKILL);
    ++kills;
  }
  auto finished = run_command(resume_args, 600s);
  ASSERT_EQ(finished.exit_code, 0) << finished.out << finished.err;

  const acquisition::JournalContents journal = acquisition::read_journal(dir / "interrupted" / "journal");
  std::vector<int> indices;
  for (const auto& o : journal.observations) indices.push_back(o.index);
  std::sort(indices.begin(), indices.end());
  ASSERT_EQ(indices.size(), 84u);
  for (int i = 0; i < 84; ++i) EXPECT_EQ(indices[static_cast<size_t>(i)], i) << "each position exactly once";
  size_t resumes = 0;
  for (const auto& n : journal.notes) resumes += n.kind == "resume";
  EXPECT_EQ(resumes, 3u);

  auto uninterrupted_args = rig.run_args((dir / "uninterrupted").string());
  uninterrupted_args.insert(uninterrupted_args.end(), kGrid.begin(), kGrid.end());
  auto straight = run_command(uninterrupted_args, 600s);
  ASSERT_EQ(straight.exit_code, 0) << straight.out << straight.err;
  for (const char* run : {"interrupted", "uninterrupted"}) {
    const fault::RunCheck check = fault::check_run(dir / run, rig.truth);
    EXPECT_TRUE(check.ok()) << run << ": " << fault::to_json(check);
    EXPECT_LT(check.worst_px, 0.3) << run;
  }
  const auto a = calib::read_result_json(dir / "interrupted" / "RESULT.json");
  const auto b = calib::read_result_json(dir / "uninterrupted" / "RESULT.json");
  EXPECT_EQ(a.n_observations, b.n_observations);
  for (int i = 0; i < model::kIntrinsicCount; ++i) {
    const auto k = static_cast<size_t>(i);
    if (!std::isfinite(a.std[k])) continue;
    // The emulator seeds each frame's noise by the scene, so the runs see the same noise: what
    // differs is the redone positions' sub-arcsecond settling and the exposure the resumed
    // session's exposure control had reached (measured: up to 0.25 sigma). A spot paired with
    // the wrong angles would move them by many sigma, and check_run below sees it directly.
    EXPECT_LT(std::abs(a.intrinsics[k] - b.intrinsics[k]), 0.5 * a.std[k]) << model::kIntrinsicNames[k];
  }
}

// Ctrl-C (SIGINT) and SIGTERM stop a run cleanly: the position in hand is journaled whole, the
// session's run_stats.json entry says it was interrupted, the exit code is 130 and the message
// gives the exact command that continues the run; following it literally completes the run
// with every position exactly once.
TEST(ResumeAfterSignal, StopsAfterThePositionInHandAndPrintsTheCommandThatContinues) {
  TempDir dir;
  testing::EmulatedRigProcess rig(dir);
  const std::filesystem::path run_dir = dir / "run";
  std::vector<std::string> command = rig.run_args(run_dir.string());
  for (const char* a : {"--psi", "-8", "8", "4", "--phi", "-8", "8", "4"}) command.push_back(a);  // 25 + 2 zero revisits
  std::string printed;  // the command the previous session printed
  size_t measured = 0;
  int session = 0;
  for (const int sig : {SIGINT, SIGTERM}) {
    const std::filesystem::path err = dir / ("err-" + std::to_string(session));
    std::vector<std::string> argv = {"/bin/sh", "-c", "exec \"$0\" \"$@\" 2>" + err.string()};
    if (printed.empty()) {
      argv.insert(argv.end(), command.begin(), command.end());
    } else {
      argv = {"/bin/sh", "-c", "exec " + printed.replace(0, std::string("goniocal").size(), GONIOCAL_CLI) + " 2>" +
                                   err.string()};
    }
    ChildProcess host(argv);
    const size_t before = journal_lines(run_dir / "journal");
    const auto deadline = std::chrono::steady_clock::now() + 300s;
    while (journal_lines(run_dir / "journal") < before + 3 && std::chrono::steady_clock::now() < deadline &&
           !host.wait(0ms)) {
      std::this_thread::sleep_for(5ms);
    }
    ASSERT_FALSE(host.wait(0ms)) << "the run ended before the signal";
    ::kill(host.pid(), sig);
    EXPECT_EQ(host.wait(120s), 130) << "signal " << sig;
    std::ifstream err_in(err);
    const std::string err_text((std::istreambuf_iterator<char>(err_in)), {});
    const size_t at = err_text.find("Continue with: ");
    ASSERT_NE(at, std::string::npos) << err_text;
    printed = err_text.substr(at + 15, err_text.find('\n', at) - at - 15);
    EXPECT_EQ(printed.rfind("goniocal run --resume " + run_dir.string() + " --port " + rig.pty + " --camera " +
                                rig.camera + " --no-progress",
                            0),
              0u)
        << printed;

    const acquisition::JournalContents journal = acquisition::read_journal(run_dir / "journal");
    EXPECT_EQ(journal.torn_bytes, 0u) << "the position in hand was finished, not cut off";
    ASSERT_FALSE(journal.notes.empty());
    EXPECT_EQ(journal.notes.back().kind, "interrupted");
    std::ifstream stats_in(run_dir / "run_stats.json");
    const nlohmann::json stats = nlohmann::json::parse(stats_in);
    ASSERT_EQ(stats["sessions"].size(), static_cast<size_t>(session + 1));
    const nlohmann::json& entry = stats["sessions"][static_cast<size_t>(session)];
    EXPECT_EQ(entry["ended"], "interrupted");
    measured += entry["positions_measured"].get<size_t>();
    EXPECT_EQ(measured, journal.observations.size()) << "the stats count what the journal holds";
    ++session;
  }
  auto finished = run_command({"/bin/sh", "-c", "exec " + printed.replace(0, 8, GONIOCAL_CLI)}, 600s);
  ASSERT_EQ(finished.exit_code, 0) << finished.out << finished.err;
  const acquisition::JournalContents journal = acquisition::read_journal(run_dir / "journal");
  std::vector<int> indices;
  for (const auto& o : journal.observations) indices.push_back(o.index);
  std::sort(indices.begin(), indices.end());
  ASSERT_EQ(indices.size(), 27u);
  for (int i = 0; i < 27; ++i) EXPECT_EQ(indices[static_cast<size_t>(i)], i) << "each position exactly once";
}

}  // namespace
}  // namespace goniocal
