// The emulator's plant file (JSON; format in plant_config.cpp): the reader, the table of its axis
// keys with their ranges, and a writer whose output the reader reads back to the same plant.
#pragma once

#include <span>
#include <string>

#include "emulator.h"

namespace goniocal::sim {

// One numeric key of an axis ("axes": {"psi": {KEY: value}}) and the range the reader accepts.
struct PlantAxisKey {
  const char* name;
  double sim_axis_params::*field;
  double min, max;
};
// Every axis key but encoder_offset (an integer, within +-1e9).
std::span<const PlantAxisKey> plant_axis_keys();

// Reads a plant file into `options`; throws std::runtime_error naming the file and the key on bad
// input ("PATH: axes.psi.natural_hz: must be within [...]").
void load_plant_config(const std::string& path, EmulatorOptions& options);

// The plant of `options` as a plant file (every key, both axes and the camera).
std::string plant_config_json(const EmulatorOptions& options);

}  // namespace goniocal::sim
