// The emulated rig's scene file (see load_scene in emulated_rig.h): apart from the rig itself so
// that it can be read (and fuzzed, tests/fuzz/scene_fuzz.cpp) without the emulator and camera.
#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>

#include "chessboard/detect.h"
#include "emulation/emulated_rig.h"
#include "io/error.h"
#include "model/camera_model.h"

namespace goniocal::emulation {
namespace {

using nlohmann::json;

[[noreturn]] void bad(const std::string& path, const std::string& what) {
  throw Error(ErrorKind::bad_input, "scene '" + path + "': " + what);
}

Eigen::Vector3d vector3(const json& j, const std::string& key, const std::string& path) {
  const json& v = j.at(key);
  if (!v.is_array() || v.size() != 3) bad(path, "'" + key + "' must be an array of 3 numbers");
  Eigen::Vector3d out;
  for (int i = 0; i < 3; ++i) {
    if (!v[static_cast<size_t>(i)].is_number()) bad(path, "'" + key + "' must be an array of 3 numbers");
    out[i] = v[static_cast<size_t>(i)].get<double>();
    if (!std::isfinite(out[i])) bad(path, "'" + key + "' holds a non-finite number");
  }
  return out;
}

}  // namespace

Scene load_scene(const std::string& path) {
  std::ifstream in(path);
  if (!in) bad(path, "cannot be opened");
  json j;
  try {
    j = json::parse(in);
  } catch (const json::exception& e) {  // parse errors, and numbers too large for a double (1e999)
    bad(path, std::string("not valid JSON: ") + e.what());
  }
  if (!j.is_object()) bad(path, "must be a JSON object");
  Scene scene;
  for (const auto& [key, value] : j.items()) {
    if (key == "intrinsics") {
      if (!value.is_object()) bad(path, "'intrinsics' must be an object");
      for (const auto& [name, x] : value.items()) {
        auto index = model::intrinsic_index(name);
        if (!index) bad(path, "'intrinsics." + name + "' is not a parameter of the model");
        if (!x.is_number()) bad(path, "'intrinsics." + name + "' must be a number");
        scene.truth.intrinsics[static_cast<size_t>(*index)] = x.get<double>();
      }
    } else if (key == "rotation_deg") {
      scene.truth.rotation_deg = vector3(j, key, path);
    } else if (key == "t_rc_mm") {
      scene.truth.t_rc_mm = vector3(j, key, path);
    } else if (key == "points") {
      if (!value.is_array() || value.empty()) bad(path, "'points' must be a non-empty array");
      scene.truth.points.clear();
      for (size_t i = 0; i < value.size(); ++i) {
        const json& p = value[i];
        calib::SimulatedPoint point;
        const std::string where = "points[" + std::to_string(i) + "]";
        if (!p.is_object() || !p.contains("id") || !p.at("id").is_string()) bad(path, "'" + where + ".id' is missing");
        point.id = p.at("id").get<std::string>();
        // The rig lights a point by its id ("" means the first): an empty or repeated id is one
        // the `led` command and the truth cannot tell apart.
        if (point.id.empty()) bad(path, "'" + where + ".id' is empty");
        for (const auto& other : scene.truth.points) {
          if (other.id == point.id) bad(path, "'" + where + ".id' repeats the id '" + point.id + "'");
        }
        if (p.contains("distance_m")) {
          if (!p.at("distance_m").is_number() || !(p.at("distance_m").get<double>() > 0)) {
            bad(path, "'" + where + ".distance_m' must be a positive number");
          }
          point.distance_m = p.at("distance_m").get<double>();
        }
        if (p.contains("direction")) {
          point.direction = vector3(p, "direction", path);
          if (point.direction.norm() < 1e-9) bad(path, "'" + where + ".direction' is zero");
          point.direction.normalize();
        }
        scene.truth.points.push_back(point);
      }
    } else if (key == "drift_px_per_hour") {
      if (!value.is_array() || value.size() != 2 || !value[0].is_number() || !value[1].is_number() ||
          !std::isfinite(value[0].get<double>()) || !std::isfinite(value[1].get<double>())) {
        bad(path, "'drift_px_per_hour' must be an array of 2 finite numbers [du, dv]");
      }
      scene.drift_px_per_hour = {value[0].get<double>(), value[1].get<double>()};
    } else if (key == "board") {
      if (!value.is_object()) bad(path, "'board' must be an object {spec, distance_m, rotation_deg}");
      SceneBoard board;
      for (const auto& [name, x] : value.items()) {
        if (name == "spec") {
          if (!x.is_string()) bad(path, "'board.spec' must be a board spec such as \"improved\"");
          board.spec = x.get<std::string>();
        } else if (name == "distance_m") {
          if (!x.is_number() || !(x.get<double>() > 0.05 && x.get<double>() < 1000)) {
            bad(path, "'board.distance_m' must be a distance in metres (0.05..1000)");
          }
          board.distance_m = x.get<double>();
        } else if (name == "rotation_deg") {
          board.rotation_deg = vector3(value, name, path);
        } else {
          bad(path, "unknown key 'board." + name + "'");
        }
      }
      try {
        (void)chessboard::parse_board_spec(board.spec);
      } catch (const Error& e) {
        bad(path, std::string("'board.spec': ") + e.what());
      }
      scene.board = board;
    } else if (key == "lit") {
      if (!value.is_string()) bad(path, "'lit' must be a point id");
      scene.lit_point = value.get<std::string>();
    } else {
      bad(path, "unknown key '" + key + "'");
    }
  }
  if (!scene.lit_point.empty()) {
    bool known = false;
    for (const auto& p : scene.truth.points) known = known || p.id == scene.lit_point;
    if (!known) bad(path, "'lit' names '" + scene.lit_point + "', which is not one of the scene's points");
  }
  return scene;
}

}  // namespace goniocal::emulation
