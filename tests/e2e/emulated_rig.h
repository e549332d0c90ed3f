// The emulated rig (goniocal-rig-emulator) as a child process for end-to-end tests: its pty, its
// camera and its ground truth. One at a time on a machine: its camera serves GigE Vision on
// 127.0.0.1:3956, so CTest serialises these tests with RESOURCE_LOCK aravis_gige_loopback.
#pragma once

#include <gtest/gtest.h>

#include <memory>
#include <string>
#include <vector>

#include "child_process.h"

namespace goniocal::testing {

struct EmulatedRigProcess {
  explicit EmulatedRigProcess(const TempDir& dir, std::vector<std::string> extra = {}) {
    truth = (dir / "truth.json").string();
    std::vector<std::string> argv = {GONIOCAL_RIG_EMULATOR, "--truth-out", truth, "--control", (dir / "control").string()};
    argv.insert(argv.end(), extra.begin(), extra.end());
    process = std::make_unique<ChildProcess>(argv);
    // Another emulated rig on this machine (another test run, a demo) holds the camera's address
    // until it ends: the emulator waits for it before it starts.
    auto p = process->wait_for_line("pty ", std::chrono::seconds(900));
    auto c = process->wait_for_line("camera ", std::chrono::seconds(30));
    auto ready = process->wait_for_line("ready", std::chrono::seconds(30));
    if (!p || !c || !ready) ADD_FAILURE() << "the emulated rig did not start";
    pty = p.value_or("");
    camera = c.value_or("");
  }

  std::vector<std::string> run_args(const std::string& directory) const {
    return {GONIOCAL_CLI, "run", "--dir", directory, "--port", pty, "--camera", camera, "--no-progress"};
  }

  std::unique_ptr<ChildProcess> process;
  std::string pty, camera, truth;
};

}  // namespace goniocal::testing
