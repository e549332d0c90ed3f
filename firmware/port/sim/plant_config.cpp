// The emulator's plant configuration file (JSON):
//   {
//     "axes": {
//       "psi": {"natural_hz": 18, "damping_ratio": 0.04, "index_deg": 1.2345, ...},
//       "phi": {...}
//     },
//     "camera": {"exposure_delay_us": 30, "exposure_us": 2000}
//   }
// Axis keys (all optional, defaults from sim_axis_params_default): steps_per_rev,
// counts_per_rev, natural_hz, damping_ratio, gear_error_arcsec, gear_error_period_deg,
// encoder_error_counts, encoder_error_period_deg, index_deg, limit_neg_deg, limit_pos_deg,
// start_deg, encoder_offset. The firmware's own configuration (speeds, windows) is not here:
// the host sets it over the protocol, as on the real rig.
#include <fstream>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <string>

#include "plant_config.h"

namespace goniocal::sim {
namespace {

const char* const kAxisNames[RIG_AXIS_COUNT] = {"psi", "phi"};

const PlantAxisKey kAxisKeys[] = {
    {"steps_per_rev", &sim_axis_params::steps_per_rev, 200, 1e9},
    {"counts_per_rev", &sim_axis_params::counts_per_rev, 1024, 1e9},
    {"natural_hz", &sim_axis_params::natural_hz, 0.5, 2000},
    {"damping_ratio", &sim_axis_params::damping_ratio, 0.0005, 10},
    {"gear_error_arcsec", &sim_axis_params::gear_error_arcsec, 0, 3600},
    {"gear_error_period_deg", &sim_axis_params::gear_error_period_deg, 0, 360},
    {"encoder_error_counts", &sim_axis_params::encoder_error_counts, 0, 1000},
    {"encoder_error_period_deg", &sim_axis_params::encoder_error_period_deg, 0, 360},
    {"index_deg", &sim_axis_params::index_deg, -180, 180},
    {"limit_neg_deg", &sim_axis_params::limit_neg_deg, -360, 360},
    {"limit_pos_deg", &sim_axis_params::limit_pos_deg, -360, 360},
    {"start_deg", &sim_axis_params::start_deg, -360, 360},
};

[[noreturn]] void bad(const std::string& path, const std::string& key, const std::string& why) {
  throw std::runtime_error(path + ": " + key + ": " + why);
}

double number(const std::string& path, const std::string& key, const nlohmann::json& value,
              double min, double max) {
  if (!value.is_number()) bad(path, key, "expected a number");
  const double v = value.get<double>();
  if (!(v >= min && v <= max)) {
    bad(path, key, "must be within [" + std::to_string(min) + ", " + std::to_string(max) + "]");
  }
  return v;
}

void load_axis(const std::string& path, const std::string& prefix, const nlohmann::json& j,
               sim_axis_params& axis) {
  if (!j.is_object()) bad(path, prefix, "expected an object");
  for (auto it = j.begin(); it != j.end(); ++it) {
    const std::string key = prefix + "." + it.key();
    if (it.key() == "encoder_offset") {
      axis.encoder_offset = static_cast<int32_t>(number(path, key, it.value(), -1e9, 1e9));
      continue;
    }
    const PlantAxisKey* known = nullptr;
    for (const PlantAxisKey& k : kAxisKeys) {
      if (it.key() == k.name) known = &k;
    }
    if (known == nullptr) bad(path, key, "unknown key");
    axis.*(known->field) = number(path, key, it.value(), known->min, known->max);
  }
  if (axis.limit_neg_deg >= axis.limit_pos_deg) bad(path, prefix, "limit_neg_deg must be below limit_pos_deg");
  if (axis.start_deg <= axis.limit_neg_deg || axis.start_deg >= axis.limit_pos_deg) {
    bad(path, prefix + ".start_deg", "must lie between the limit switches");
  }
}

}  // namespace

std::span<const PlantAxisKey> plant_axis_keys() { return kAxisKeys; }

// Here rather than in emulator.cpp: the plant defaults and the file that overrides them belong
// together, and the plant-config fuzz target (tests/fuzz/plant_config_fuzz.cpp) links this file alone.
EmulatorOptions::EmulatorOptions() {
  for (int axis = 0; axis < static_cast<int>(RIG_AXIS_COUNT); ++axis) {
    sim_axis_params_default(&axes[axis], axis);
  }
}

void load_plant_config(const std::string& path, EmulatorOptions& options) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error(path + ": cannot open");
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(in);
  } catch (const nlohmann::json::exception& e) {
    bad(path, "(file)", std::string("not valid JSON: ") + e.what());
  }
  if (!j.is_object()) bad(path, "(top level)", "expected an object");
  for (auto it = j.begin(); it != j.end(); ++it) {
    if (it.key() == "axes") {
      if (!it.value().is_object()) bad(path, "axes", "expected an object");
      for (auto a = it.value().begin(); a != it.value().end(); ++a) {
        const int axis = a.key() == kAxisNames[0] ? 0 : a.key() == kAxisNames[1] ? 1 : -1;
        if (axis < 0) bad(path, "axes." + a.key(), "unknown axis (psi or phi)");
        load_axis(path, "axes." + a.key(), a.value(), options.axes[axis]);
      }
    } else if (it.key() == "camera") {
      if (!it.value().is_object()) bad(path, "camera", "expected an object");
      for (auto c = it.value().begin(); c != it.value().end(); ++c) {
        const std::string key = "camera." + c.key();
        if (c.key() == "exposure_delay_us") {
          options.exposure_delay_us = static_cast<uint32_t>(number(path, key, c.value(), 0, 1e6));
        } else if (c.key() == "exposure_us") {
          options.exposure_us = static_cast<uint32_t>(number(path, key, c.value(), 1, 1e7));
        } else {
          bad(path, key, "unknown key");
        }
      }
    } else {
      bad(path, it.key(), "unknown key (axes, camera)");
    }
  }
}

std::string plant_config_json(const EmulatorOptions& options) {
  nlohmann::json j;
  for (int a = 0; a < static_cast<int>(RIG_AXIS_COUNT); ++a) {
    nlohmann::json& axis = j["axes"][kAxisNames[a]];
    for (const PlantAxisKey& k : kAxisKeys) axis[k.name] = options.axes[a].*(k.field);
    axis["encoder_offset"] = options.axes[a].encoder_offset;
  }
  j["camera"] = {{"exposure_delay_us", options.exposure_delay_us}, {"exposure_us", options.exposure_us}};
  return j.dump(2) + "\n";
}

}  // namespace goniocal::sim
