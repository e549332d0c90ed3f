// The soak's injections that run_faults_test.cpp does not make, on a small grid: duplicated link
// frames throughout, a cable pulled while positions are being measured, and a stalled axis that
// stops the run for a person; the person clears it and resumes, and the run completes with every
// position exactly once and every spot where the ground truth puts it at its latched angles.
#include <gtest/gtest.h>

#include <chrono>
#include <future>
#include <nlohmann/json.hpp>
#include <thread>

#include "acquisition/journal.h"
#include "emulated_rig.h"
#include "emulator_process.h"
#include "io/error.h"
#include "run_check.h"

namespace goniocal {
namespace {

using namespace std::chrono_literals;
using testing::run_command;
using testing::TempDir;

std::string control(const std::filesystem::path& socket_path, const std::string& line) {
  return emulator_test::control_request(socket_path.string(), line);
}

nlohmann::json injected(const std::filesystem::path& socket_path) {
  const std::string reply = control(socket_path, "status");
  EXPECT_EQ(reply.rfind("ok ", 0), 0u) << reply;
  return reply.size() > 3 ? nlohmann::json::parse(reply.substr(3))["injected"] : nlohmann::json::object();
}

// Waits until the run's journal holds `count` observations (the run is measuring), or the run ends.
bool wait_for_positions(const std::filesystem::path& journal, size_t count, std::future<testing::CommandResult>& run) {
  for (;;) {
    if (run.wait_for(100ms) == std::future_status::ready) return false;
    try {
      if (std::filesystem::exists(journal) && acquisition::read_journal(journal).observations.size() >= count) return true;
    } catch (const Error&) {
      // a line being written: look again
    }
  }
}

TEST(Soak, DuplicatedFramesADisconnectWhileMeasuringAndAStalledAxisThenResumeKeepEveryPositionOnce) {
  TempDir dir;
  const auto socket = dir / "control";
  testing::EmulatedRigProcess rig(dir, {"--inject", "link-duplicate 0.02", "--seed", "23"});
  const std::string run_dir = (dir / "run").string();
  auto args = rig.run_args(run_dir);
  for (const char* a : {"--psi", "-6", "6", "3", "--phi", "-6", "6", "3"}) args.push_back(a);
  auto run = std::async(std::launch::async, [&] { return run_command(args, 300s); });

  ASSERT_TRUE(wait_for_positions(dir / "run" / "journal", 4, run)) << run.get().err;
  ASSERT_EQ(control(socket, "disconnect 1500"), "ok");  // the cable is out mid-run
  ASSERT_TRUE(wait_for_positions(dir / "run" / "journal", 12, run)) << run.get().err;
  ASSERT_EQ(control(socket, "stall phi on"), "ok");
  const testing::CommandResult stopped = run.get();
  ASSERT_EQ(stopped.exit_code, 7) << stopped.out << stopped.err;  // a fault that needs a person
  EXPECT_NE(stopped.err.find("stall"), std::string::npos) << stopped.err;
  EXPECT_NE(stopped.err.find("goniocal run --resume " + run_dir), std::string::npos) << stopped.err;
  const size_t kept = acquisition::read_journal(dir / "run" / "journal").observations.size();

  // The person frees the axis and clears the alarm, then resumes.
  ASSERT_EQ(control(socket, "stall phi off"), "ok");
  auto cleared = run_command({GONIOCAL_CLI, "rig", "clear-fault", "--port", rig.pty}, 60s);
  ASSERT_EQ(cleared.exit_code, 0) << cleared.out << cleared.err;
  auto resume_args = rig.run_args(run_dir);
  resume_args.push_back("--resume");
  auto resumed = run_command(resume_args, 300s);
  ASSERT_EQ(resumed.exit_code, 0) << resumed.out << resumed.err;

  const fault::RunCheck check = fault::check_run(dir / "run", rig.truth);
  EXPECT_TRUE(check.ok()) << fault::to_json(check);
  EXPECT_EQ(check.journaled, check.planned);
  EXPECT_GE(kept, 12u);
  EXPECT_EQ(check.resumes, 1u);
  EXPECT_EQ(check.faults, 1u);
  const nlohmann::json counts = injected(socket);
  EXPECT_GT(counts.value("frames_duplicated", 0), 0) << counts;
  EXPECT_EQ(counts.value("disconnects", 0), 1) << counts;
  EXPECT_EQ(counts.value("stall", 0), 1) << counts;
}

}  // namespace
}  // namespace goniocal
