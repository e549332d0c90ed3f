// The emulated rig: the real firmware core on the simulated table (sim::Emulator) with a
// virtual measuring camera whose LED images follow a ground-truth camera model. It is what the
// README's demo and the end-to-end tests calibrate: the host sees a serial port and a GigE
// Vision camera, exactly as on a real rig.
#pragma once

#include <memory>
#include <mutex>
#include <optional>
#include <string>

#include "calib/simulate.h"
#include "emulation/virtual_camera.h"
#include "emulator.h"

namespace goniocal::emulation {

// A chessboard standing in front of the table instead of the LEDs (for board plans): the centre
// of its printed extent on the table's zero direction at `distance_m`, turned by rotation_deg
// (x, y, z, applied in that order) about that centre.
struct SceneBoard {
  std::string spec = "improved";  // as for `goniocal chessboard detect --board`
  double distance_m = 1.5;
  Eigen::Vector3d rotation_deg = Eigen::Vector3d::Zero();
};

// What the camera sees: the camera model, its pose on the table and the LEDs (or a board). The defaults are
// the published experiment's camera, slightly rotated on the table, one LED at 3.75 m.
struct Scene {
  calib::SimulationConfig truth;  // camera, intrinsics, rotation_deg, t_rc_mm, points
  std::string lit_point;          // the LED that is on; "" = the first
  // Thermal drift of camera, table or LED over a night: the spot moves this far per hour of the
  // emulator's (virtual) time, the same at every angle, as a camera turning on its mount would.
  Eigen::Vector2d drift_px_per_hour = Eigen::Vector2d::Zero();
  std::optional<SceneBoard> board;  // set: every frame shows this board, no LED
};

// Reads a scene file (JSON: {"intrinsics": {ax...}, "rotation_deg": [x,y,z], "t_rc_mm": [x,y,z],
// "points": [{"id", "distance_m", "direction": [x,y,z]}], "lit": "id", "drift_px_per_hour": [du,dv],
// "board": {"spec", "distance_m", "rotation_deg": [x,y,z]}});
// absent keys keep the
// defaults. Throws Error(bad_input) naming the file and key.
Scene load_scene(const std::string& path);

class EmulatedRig {
 public:
  EmulatedRig(const sim::EmulatorOptions& emulator_options, const Scene& scene, const VirtualCameraOptions& camera);
  ~EmulatedRig();

  sim::Emulator& emulator() { return *emulator_; }
  VirtualCamera& camera() { return *camera_; }
  const calib::CalibrationResult& truth() const { return truth_; }

  // The control commands it adds to the emulator's (sim::Emulator::add_commands), served on the
  // emulator's control socket and by emulator().command().
  static constexpr const char* kCommands = "led ID|off, camera-drop P, camera-vanish, camera-status";

 private:
  void on_trigger(const sim::TriggerEvent& event);
  // "led ID|off", "camera-drop P", "camera-vanish", "camera-status"; nullopt for other lines.
  std::optional<std::string> camera_command(const std::string& line);

  // The frame's board at the table's true angles (board scenes only).
  BoardInView board_at(double psi_deg, double phi_deg) const;

  Scene scene_;
  calib::CalibrationResult truth_;
  std::shared_ptr<const chessboard::PrintedShape> board_shape_;
  Eigen::Matrix3d world_from_board_ = Eigen::Matrix3d::Identity();  // board mm -> table frame at zero, mm
  Eigen::Vector3d world_board_origin_mm_ = Eigen::Vector3d::Zero();
  double board_square_mm_ = 1.0;
  std::unique_ptr<VirtualCamera> camera_;
  std::unique_ptr<sim::Emulator> emulator_;
  std::mutex lit_mutex_;
  std::string lit_;
};

}  // namespace goniocal::emulation
