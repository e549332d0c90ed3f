#include "emulation/emulated_rig.h"

#include <cmath>
#include <cstring>
#include <sstream>

#include "calib/rotary_solver.h"
#include "chessboard/detect.h"
#include "model/camera_model.h"

#include <Eigen/Geometry>
#include <opencv2/calib3d.hpp>
#include "io/error.h"

namespace goniocal::emulation {

EmulatedRig::EmulatedRig(const sim::EmulatorOptions& emulator_options, const Scene& scene,
                         const VirtualCameraOptions& camera)
    : scene_(scene) {
  calib::SimulationConfig truth_only = scene.truth;
  truth_only.psi = {0, 0, 1};
  truth_only.phi = {0, 0, 1};
  truth_only.noise_px = 0;
  truth_ = calib::simulate(truth_only).truth;
  lit_ = scene.lit_point.empty() ? scene.truth.points.front().id : scene.lit_point;
  if (scene.board) {
    // The spec owns what the shape's colour function reads: keep both alive together.
    auto spec = std::make_shared<chessboard::BoardSpec>(chessboard::parse_board_spec(scene.board->spec));
    chessboard::PrintedShape shape = spec->improved  ? chessboard::printed_shape(spec->improved_board)
                                     : spec->charuco ? chessboard::printed_shape(spec->charuco_board)
                                                     : chessboard::printed_shape(spec->plain_board);
    if (!shape.keep_alive) shape.keep_alive = spec;
    const double square = board_square_mm_ = spec->square_mm();
    const cv::Rect2d paper = shape.paper;
    board_shape_ = std::make_shared<const chessboard::PrintedShape>(std::move(shape));
    world_from_board_ = model::rotation_xyz_deg(scene.board->rotation_deg);
    const Eigen::Vector3d centre_mm((paper.x + paper.width / 2) * square, (paper.y + paper.height / 2) * square, 0);
    world_board_origin_mm_ = Eigen::Vector3d(0, 0, scene.board->distance_m * 1000.0) - world_from_board_ * centre_mm;
  }
  camera_ = std::make_unique<VirtualCamera>(camera);
  emulator_ = std::make_unique<sim::Emulator>(emulator_options);
  emulator_->add_trigger_hook([this](const sim::TriggerEvent& event) { on_trigger(event); });
  emulator_->add_commands(kCommands, [this](const std::string& line) { return camera_command(line); });
}

EmulatedRig::~EmulatedRig() = default;

BoardInView EmulatedRig::board_at(double psi_deg, double phi_deg) const {
  // p_C = R_RC R_i p_table + t_RC, with the board's points in the table frame at zero.
  const double psi = psi_deg * model::kDegToRad, phi = phi_deg * model::kDegToRad;
  const Eigen::Matrix3d camera_from_board = truth_.R_rc * model::table_rotation(psi, phi) * world_from_board_;
  const Eigen::Vector3d t = model::table_to_camera(truth_.R_rc, psi, phi, world_board_origin_mm_,
                                                   truth_.t_rc_mm.value_or(Eigen::Vector3d::Zero()));
  cv::Matx33d rotation;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) rotation(i, j) = camera_from_board(i, j);
  cv::Vec3d rvec;
  cv::Rodrigues(rotation, rvec);
  return {board_shape_,
          std::make_shared<chessboard::ModelCameraView>(truth_.intrinsics, rvec, cv::Vec3d(t.x(), t.y(), t.z()), board_square_mm_)};
}

void EmulatedRig::on_trigger(const sim::TriggerEvent& event) {
  if (board_shape_) {
    // The scene is the table's angle to 0.01 deg, as for the LED.
    const auto key = std::hash<std::string>{}("board@" + std::to_string(std::lround(event.from_index_deg[0] * 100)) + "," +
                                              std::to_string(std::lround(event.from_index_deg[1] * 100)));
    camera_->trigger(board_at(event.from_index_deg[0], event.from_index_deg[1]), key);
    return;
  }
  std::string lit;
  {
    std::lock_guard lock(lit_mutex_);
    lit = lit_;
  }
  calib::Observation where;
  where.point = lit;
  // The camera sees the table where it truly is, not where the encoders say it is.
  where.psi_deg = event.from_index_deg[0];
  where.phi_deg = event.from_index_deg[1];
  double uv[2];
  std::optional<SpotInView> spot;
  if (!lit.empty() && calib::predict_observation(truth_, where, uv)) {
    const double hours = static_cast<double>(event.info.tick) / SIM_TICK_HZ / 3600.0;
    spot = SpotInView{uv[0] + scene_.drift_px_per_hour[0] * hours, uv[1] + scene_.drift_px_per_hour[1] * hours};
  }
  // Angles rounded to 0.01 deg name the scene: far coarser than the settle window, far finer
  // than any grid step.
  const auto key = std::hash<std::string>{}(lit + "@" + std::to_string(std::lround(where.psi_deg * 100)) + "," +
                                            std::to_string(std::lround(where.phi_deg * 100)));
  camera_->trigger(spot, key);
}

std::optional<std::string> EmulatedRig::camera_command(const std::string& line) {
  std::istringstream words(line);
  std::string verb;
  words >> verb;
  if (verb == "led") {
    std::string id;
    words >> id;
    if (id != "off") {
      bool known = false;
      for (const auto& p : truth_.points) known |= p.id == id;
      if (!known) return "error led: no point '" + id + "' in the scene";
    }
    std::lock_guard lock(lit_mutex_);
    lit_ = id == "off" ? "" : id;
    return "ok led " + id;
  }
  if (verb == "camera-drop") {
    double p = -1;
    words >> p;
    if (!(p >= 0 && p <= 1)) return "error camera-drop needs a probability in [0, 1]";
    camera_->set_drop_ratio(p);
    return "ok camera-drop";
  }
  if (verb == "camera-vanish") {
    camera_->vanish();
    return "ok camera-vanish";
  }
  if (verb == "camera-status") {
    return "ok triggers " + std::to_string(camera_->triggers()) + " rendered " +
           std::to_string(camera_->frames_rendered()) + " dropped " + std::to_string(camera_->frames_dropped()) +
           " ignored " + std::to_string(camera_->triggers_ignored());
  }
  return std::nullopt;
}

}  // namespace goniocal::emulation
