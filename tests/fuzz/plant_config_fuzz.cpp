// libFuzzer target: the emulator's plant configuration (firmware/port/sim/plant_config.cpp,
// `load_plant_config`, read by goniocal-emulator and goniocal-rig-emulator --plant). Any file
// either reads or is refused with std::runtime_error naming the file and the key (that module
// does not use goniocal::Error; any other exception is a bug). What reads is a plant the
// simulation can run: every value within its documented range, the start between the limit
// switches (checked here against the documented ranges, not the reader's own table); written back
// by the module's writer (plant_config_json) it reads the same; and both axes, built from it and
// driven a few hundred microsteps each way, stay finite.
#include <cmath>
#include <cstdint>
#include <stdexcept>
#include <string>

#include <nlohmann/json.hpp>

#include "fuzz_support.h"
#include "plant_config.h"

using namespace goniocal;

namespace {

const char* const kAxisNames[RIG_AXIS_COUNT] = {"psi", "phi"};

// load_plant_config on `text` as the file `name`; its refusals become Error(bad_input) once
// checked to name the file, so fuzz::round_trip can judge them.
sim::EmulatorOptions read_plant(const std::string& text, const std::string& name) {
  const std::string path = fuzz::write_scratch(name, text).string();
  sim::EmulatorOptions options;
  try {
    sim::load_plant_config(path, options);
  } catch (const std::runtime_error& e) {
    if (std::string_view(e.what()).rfind(path + ": ", 0) != 0)
      fuzz::fail(std::string("a refusal that does not start with the file's name: ") + e.what());
    throw Error(ErrorKind::bad_input, e.what());
  }
  return options;
}

void check_axis(const sim_axis_params& p, const char* name) {
  auto within = [&](double v, double lo, double hi, const char* what) {
    if (!(v >= lo && v <= hi)) fuzz::fail(std::string(name) + "." + what + " outside its range: " + std::to_string(v));
  };
  // The reader's own table says each key's range: what it let through keeps to it (defaults too).
  for (const sim::PlantAxisKey& key : sim::plant_axis_keys()) within(p.*(key.field), key.min, key.max, key.name);
  // The documented ranges, written out here: the oracle does not trust the table it checks.
  within(p.steps_per_rev, 200, 1e9, "steps_per_rev");
  within(p.counts_per_rev, 1024, 1e9, "counts_per_rev");
  within(p.natural_hz, 0.5, 2000, "natural_hz");
  within(p.damping_ratio, 0.0005, 10, "damping_ratio");
  if (!(p.limit_neg_deg < p.start_deg && p.start_deg < p.limit_pos_deg)) fuzz::fail(std::string(name) + " starts outside its limits");

  sim_axis axis;
  sim_axis_init(&axis, &p);
  for (int i = 0; i < 600; ++i) {
    axis.direction_positive = i < 300;
    sim_axis_step(&axis);
    (void)sim_axis_advance(&axis, 1.0 / SIM_TICK_HZ);
    if (!std::isfinite(axis.angle_deg) || !std::isfinite(axis.velocity_dps)) fuzz::fail(std::string(name) + " diverged");
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const auto options = fuzz::round_trip(data, size, "plant.json", read_plant, sim::plant_config_json);
  if (!options) return 0;
  for (int a = 0; a < static_cast<int>(RIG_AXIS_COUNT); ++a) check_axis(options->axes[a], kAxisNames[a]);
  if (options->exposure_us < 1) fuzz::fail("an exposure of 0 us");
  return 0;
}
