// goniocal-rig-emulator: the whole emulated rig for the unattended run: the firmware on the
// simulated table (as goniocal-emulator) plus the virtual GigE Vision camera that images the LED.
//
//   goniocal-rig-emulator [--plant FILE] [--scene FILE] [--truth-out FILE] [--ground-truth FILE]
//                         [--control SOCKET] [--speed X|max] [--seed N] [--camera-drop P]
//                         [--camera-serial S] [--inject CMD]... [--inject-at SECONDS CMD]...
//                         [--inject-after WALL_SECONDS CMD]...
//
// --inject-at is the firmware's virtual time, --inject-after wall-clock time since start (as in
// goniocal-emulator; both take the firmware and plant's commands).
// Prints, one per line: "pty /dev/pts/N", "camera aravis:<device id>", "control SOCKET" (if
// given), "truth FILE" (if given), then "ready". Control commands: those of goniocal-emulator,
// plus "led ID|off", "camera-drop P", "camera-vanish", "camera-status".
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <utility>
#include <vector>

#include "calib/result.h"
#include "emulation/emulated_rig.h"
#include "io/error.h"

namespace {

goniocal::emulation::EmulatedRig* g_rig = nullptr;

void on_signal(int) {
  if (g_rig) g_rig->stop();
}

[[noreturn]] void usage(const std::string& why) {
  std::fprintf(stderr,
               "goniocal-rig-emulator: %s\n"
               "usage: goniocal-rig-emulator [--plant FILE] [--scene FILE] [--truth-out FILE] [--ground-truth FILE]\n"
               "         [--control SOCKET] [--speed X|max] [--seed N] [--camera-drop P] [--camera-serial S]\n"
               "         [--inject CMD]... [--inject-at VIRTUAL_SECONDS CMD]... [--inject-after WALL_SECONDS CMD]...\n",
               why.c_str());
  std::exit(2);
}

double number(const std::string& flag, const char* text) {
  char* end = nullptr;
  const double v = std::strtod(text, &end);
  if (*text == '\0' || *end != '\0') usage(flag + " needs a number, got '" + text + "'");
  return v;
}

}  // namespace

int main(int argc, char** argv) {
  goniocal::sim::EmulatorOptions emulator;
  goniocal::emulation::VirtualCameraOptions camera;
  std::string plant, scene_path, truth_out, control;
  std::vector<std::string> injections;
  std::vector<std::pair<double, std::string>> timed, timed_real;
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    auto value = [&]() -> const char* {
      if (i + 1 >= argc) usage(arg + " needs a value");
      return argv[++i];
    };
    if (arg == "--plant") plant = value();
    else if (arg == "--scene") scene_path = value();
    else if (arg == "--truth-out") truth_out = value();
    else if (arg == "--ground-truth") emulator.ground_truth_path = value();
    else if (arg == "--control") control = value();
    else if (arg == "--speed") {
      const std::string v = value();
      emulator.speed = v == "max" ? 0.0 : number(arg, v.c_str());
    } else if (arg == "--seed") {
      emulator.seed = static_cast<uint64_t>(number(arg, value()));
      camera.seed = emulator.seed;
    } else if (arg == "--camera-drop") camera.drop_ratio = number(arg, value());
    else if (arg == "--camera-serial") camera.serial = value();
    else if (arg == "--inject") injections.emplace_back(value());
    else if (arg == "--inject-at") {
      const double at = number(arg, value());
      timed.emplace_back(at, value());
    } else if (arg == "--inject-after") {
      const double at = number(arg, value());
      timed_real.emplace_back(at, value());
    } else if (arg == "--help" || arg == "-h") usage("the emulated rig: firmware, table and camera");
    else usage("unknown argument '" + arg + "'");
  }
  try {
    if (!plant.empty()) goniocal::sim::load_plant_config(plant, emulator);
    const goniocal::emulation::Scene scene =
        scene_path.empty() ? goniocal::emulation::Scene{} : goniocal::emulation::load_scene(scene_path);
    goniocal::emulation::EmulatedRig rig(emulator, scene, camera);
    for (const std::string& cmd : injections) {
      const std::string reply = rig.command(cmd);
      if (reply.rfind("ok", 0) != 0) usage("--inject '" + cmd + "': " + reply);
    }
    for (const auto& [at, cmd] : timed) rig.emulator().command_at(at, cmd);
    for (const auto& [at, cmd] : timed_real) rig.emulator().command_after(at, cmd);
    if (!control.empty()) rig.serve_control(control);
    if (!truth_out.empty()) goniocal::calib::write_result_json(truth_out, rig.truth());
    std::printf("pty %s\n", rig.emulator().pty_path().c_str());
    std::printf("camera aravis:%s\n", rig.camera().device_id().c_str());
    if (!control.empty()) std::printf("control %s\n", control.c_str());
    if (!truth_out.empty()) std::printf("truth %s\n", truth_out.c_str());
    std::printf("ready\n");
    std::fflush(stdout);
    g_rig = &rig;
    std::signal(SIGINT, on_signal);
    std::signal(SIGTERM, on_signal);
    std::signal(SIGPIPE, SIG_IGN);
    rig.run();
    g_rig = nullptr;
    // Aravis' fake camera can block its own teardown on a stream nobody reads any more: the
    // process is ending, so leave without destructors (the OS closes sockets and the pty).
    if (!control.empty()) std::remove(control.c_str());
    std::fflush(nullptr);
    std::_Exit(0);
  } catch (const goniocal::Error& e) {
    std::fprintf(stderr, "goniocal-rig-emulator: error: %s\n", e.what());
    return e.exit_code();
  } catch (const std::exception& e) {
    std::fprintf(stderr, "goniocal-rig-emulator: error: %s\n", e.what());
    return 3;
  }
  return 0;
}
