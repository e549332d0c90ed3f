// goniocal-rig-emulator: the whole emulated rig for the unattended run: the firmware on the
// simulated table (goniocal-emulator's front: the same options, control commands and output
// lines) plus the virtual GigE Vision camera that images the LED, with its scene options.
// `goniocal-rig-emulator --help` documents every option.
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <stdexcept>
#include <string>

#include "calib/result.h"
#include "emulation/emulated_rig.h"
#include "emulator_cli.h"
#include "io/error.h"
#include "plant_config.h"

namespace {

using goniocal::sim::EmulatorFront;

EmulatorFront rig_front(std::string& scene_path, std::string& truth_out, goniocal::emulation::VirtualCameraOptions& camera) {
  EmulatorFront front;
  front.program = "goniocal-rig-emulator";
  front.summary = "the emulated rig: the rig firmware on a simulated two-axis table and a virtual GigE Vision camera "
                  "imaging the LED (or a chessboard) from the table's true angles";
  front.options = {
      {"--scene", "FILE",
       "what the camera sees: its model, its pose on the table, the LEDs or a board, drift (JSON; "
       "host/emulation/emulated_rig.h)",
       [&scene_path](const std::string& v) { scene_path = v; }},
      {"--truth-out", "FILE", "write the scene's ground-truth calibration (RESULT.json format) before \"ready\"",
       [&truth_out](const std::string& v) { truth_out = v; }},
      {"--camera-drop", "P", "the share of triggers whose frame is lost, 0..1 (default 0)",
       [&camera](const std::string& v) {
         camera.drop_ratio = goniocal::sim::parse_number("--camera-drop", v);
         if (!(camera.drop_ratio >= 0 && camera.drop_ratio <= 1))
           throw std::invalid_argument("--camera-drop needs a probability 0..1, got '" + v + "'");
       }},
      {"--camera-serial", "S", "the camera's serial number, at most 15 characters (default goniocal-rig)",
       [&camera](const std::string& v) {
         if (v.empty() || v.size() > 15) throw std::invalid_argument("--camera-serial needs 1..15 characters, got '" + v + "'");
         camera.serial = v;
       }},
  };
  front.commands = std::string("and the camera's: ") + goniocal::emulation::EmulatedRig::kCommands +
                   " (led: which of the scene's points is lit)";
  front.prints = "\"camera aravis:DEVICE\", \"truth FILE\" (with --truth-out)";
  front.examples = {
      "goniocal-rig-emulator --truth-out truth.json --control /tmp/rig.sock   # then: goniocal run --port PTY --camera "
      "aravis:DEVICE ...",
      "goniocal-rig-emulator --scene scene.json --seed 3 --camera-drop 0.05 --inject 'link-corrupt 0.001'",
      "goniocal-rig-emulator --no-pty --tcp 0 --reset-cause watchdog --speed max"};
  return front;
}

}  // namespace

int main(int argc, char** argv) {
  namespace emulation = goniocal::emulation;
  std::string scene_path, truth_out;
  emulation::VirtualCameraOptions camera;
  const EmulatorFront front = rig_front(scene_path, truth_out, camera);
  goniocal::sim::EmulatorCommandLine line = goniocal::sim::parse_emulator_command_line(front, argc, argv);
  if (line.seed_given) camera.seed = line.options.seed;
  try {
    if (!line.plant_path.empty()) goniocal::sim::load_plant_config(line.plant_path, line.options);
    const emulation::Scene scene = scene_path.empty() ? emulation::Scene{} : emulation::load_scene(scene_path);
    emulation::EmulatedRig rig(line.options, scene, camera);
    goniocal::sim::apply_injections(front, line, rig.emulator());
    if (!truth_out.empty()) goniocal::calib::write_result_json(truth_out, rig.truth());
    goniocal::sim::print_endpoints(rig.emulator(), line.options);
    std::printf("camera aravis:%s\n", rig.camera().device_id().c_str());
    if (!truth_out.empty()) std::printf("truth %s\n", truth_out.c_str());
    goniocal::sim::run_until_signal(rig.emulator());
    // Aravis' fake camera can block its own teardown on a stream nobody reads any more: the
    // process is ending, so leave without destructors (the OS closes sockets and the pty).
    if (!line.options.control_path.empty()) std::remove(line.options.control_path.c_str());
    std::fflush(nullptr);
    std::_Exit(0);
  } catch (const goniocal::Error& e) {
    std::fprintf(stderr, "goniocal-rig-emulator: error: %s\n", e.what());
    return e.exit_code();
  } catch (const std::exception& e) {
    std::fprintf(stderr, "goniocal-rig-emulator: error: %s\n", e.what());
    return 3;
  }
}
