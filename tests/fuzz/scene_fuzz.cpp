// libFuzzer target: the emulated rig's scene file (host/emulation/scene.cpp, `load_scene`, read by
// goniocal-rig-emulator --scene and the end-to-end tests). Any file either reads or is refused
// with Error(bad_input) naming it. What reads is a scene the rig can show: at least one point,
// ids non-empty and distinct, `lit` one of them (or none), distances positive, directions unit
// vectors, every number finite, a board spec that parses; written back as a scene file it reads
// the same; and the ground truth the rig derives from it (calib::simulate at one position, as
// EmulatedRig's constructor does) is made without an exception and is finite.
#include <cmath>
#include <cstdint>
#include <set>
#include <string>

#include <nlohmann/json.hpp>

#include "calib/simulate.h"
#include "chessboard/detect.h"
#include "emulation/emulated_rig.h"
#include "fuzz_support.h"
#include "model/camera_model.h"

using namespace goniocal;
using nlohmann::json;

namespace {

json vector_json(const Eigen::Vector3d& v) { return json::array({v.x(), v.y(), v.z()}); }

// Every field load_scene reads, in its own file format.
std::string scene_to_json(const emulation::Scene& scene) {
  json j;
  for (size_t i = 0; i < model::kIntrinsicNames.size(); ++i)
    j["intrinsics"][std::string(model::kIntrinsicNames[i])] = scene.truth.intrinsics[i];
  j["rotation_deg"] = vector_json(scene.truth.rotation_deg);
  j["t_rc_mm"] = vector_json(scene.truth.t_rc_mm);
  for (const auto& p : scene.truth.points)
    j["points"].push_back({{"id", p.id}, {"distance_m", p.distance_m}, {"direction", vector_json(p.direction)}});
  if (!scene.lit_point.empty()) j["lit"] = scene.lit_point;
  j["drift_px_per_hour"] = json::array({scene.drift_px_per_hour[0], scene.drift_px_per_hour[1]});
  if (scene.board) {
    j["board"] = {{"spec", scene.board->spec},
                  {"distance_m", scene.board->distance_m},
                  {"rotation_deg", vector_json(scene.board->rotation_deg)}};
  }
  return j.dump();
}

bool finite(const Eigen::Vector3d& v) { return v.allFinite(); }

void check_scene(const emulation::Scene& scene) {
  for (double x : scene.truth.intrinsics)
    if (!std::isfinite(x)) fuzz::fail("a non-finite intrinsic");
  if (!finite(scene.truth.rotation_deg) || !finite(scene.truth.t_rc_mm)) fuzz::fail("a non-finite pose");
  if (!scene.drift_px_per_hour.allFinite()) fuzz::fail("a non-finite drift");
  if (scene.truth.points.empty()) fuzz::fail("a scene without points");
  std::set<std::string> ids;
  for (const auto& p : scene.truth.points) {
    if (p.id.empty()) fuzz::fail("a point with an empty id (the rig shows no LED for it)");
    if (!ids.insert(p.id).second) fuzz::fail("two points with the id '" + p.id + "'");
    if (!(p.distance_m > 0) || !std::isfinite(p.distance_m)) fuzz::fail("a point distance not a positive number");
    if (!finite(p.direction) || std::abs(p.direction.norm() - 1) > 1e-12) fuzz::fail("a direction that is not a unit vector");
  }
  if (!scene.lit_point.empty() && !ids.count(scene.lit_point))
    fuzz::fail("'lit' names the point '" + scene.lit_point + "' that the scene does not have");
  if (scene.board) {
    if (!(scene.board->distance_m > 0) || !finite(scene.board->rotation_deg)) fuzz::fail("a board placed nowhere");
    if (!fuzz::accepts([&] { (void)chessboard::parse_board_spec(scene.board->spec); }))
      fuzz::fail("a board spec the detector refuses: " + scene.board->spec);
  }
}

bool same(const emulation::Scene& a, const emulation::Scene& b) {
  if (a.truth.intrinsics != b.truth.intrinsics || a.truth.rotation_deg != b.truth.rotation_deg ||
      a.truth.t_rc_mm != b.truth.t_rc_mm || a.lit_point != b.lit_point || a.drift_px_per_hour != b.drift_px_per_hour ||
      a.truth.points.size() != b.truth.points.size() || a.board.has_value() != b.board.has_value())
    return false;
  for (size_t i = 0; i < a.truth.points.size(); ++i) {
    const auto &p = a.truth.points[i], &q = b.truth.points[i];
    // The reader normalises directions: a unit vector may come back one rounding away.
    if (p.id != q.id || p.distance_m != q.distance_m || (p.direction - q.direction).norm() > 1e-15) return false;
  }
  return !a.board || (a.board->spec == b.board->spec && a.board->distance_m == b.board->distance_m &&
                      a.board->rotation_deg == b.board->rotation_deg);
}

// load_scene on `text` as the file `name`; a refusal must name the file.
emulation::Scene read_scene(const std::string& name, const std::string& text) {
  const std::string path = fuzz::write_scratch(name, text).string();
  try {
    return emulation::load_scene(path);
  } catch (const Error& e) {
    if (std::string_view(e.what()).find(path) == std::string_view::npos)
      fuzz::fail(std::string("a refusal that does not name the file: ") + e.what());
    throw;
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  emulation::Scene scene;
  if (!fuzz::accepts([&] { scene = read_scene("scene.json", text); })) return 0;
  check_scene(scene);
  const std::string written = scene_to_json(scene);
  emulation::Scene back;
  std::string why;
  if (!fuzz::accepts([&] { back = read_scene("again.json", written); }, ErrorKind::bad_input, &why))
    fuzz::fail("a scene written back is refused: " + why + "\n" + written);
  if (!same(scene, back)) fuzz::fail("the scene round trip changed it:\n" + written);

  // What EmulatedRig's constructor makes of it.
  calib::SimulationConfig truth_only = scene.truth;
  truth_only.psi = {0, 0, 1};
  truth_only.phi = {0, 0, 1};
  truth_only.noise_px = 0;
  calib::Simulation truth;
  try {
    truth = calib::simulate(truth_only);
  } catch (const std::exception& e) {
    fuzz::fail(std::string("an accepted scene the emulated rig cannot make its truth from: ") + e.what());
  }
  for (double x : truth.truth.intrinsics)
    if (!std::isfinite(x)) fuzz::fail("a truth with a non-finite intrinsic");
  if (!truth.truth.R_rc.allFinite()) fuzz::fail("a truth with a non-finite rotation");
  return 0;
}
