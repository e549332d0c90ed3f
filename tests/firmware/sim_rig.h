// A rig_core instance running on the simulated board, for the core's unit tests.
#pragma once

#include <cstdint>
#include <functional>
#include <stdexcept>
#include <string>
#include <vector>

extern "C" {
#include "board.h"
#include "rig/core.h"
}

namespace goniocal::firmware_test {

class SimRig {
 public:
  explicit SimRig(std::function<void(sim_axis_params*)> tune = nullptr,
                  rig_reset_cause reset = RIG_RESET_POWER_ON) {
    sim_axis_params params[RIG_AXIS_COUNT];
    for (int axis = 0; axis < static_cast<int>(RIG_AXIS_COUNT); ++axis) {
      sim_axis_params_default(&params[axis], axis);
      if (tune) tune(&params[axis]);
    }
    sim_board_init(&board, params);
    board.reset_cause = reset;
    sim_board_attach_core(&board, &core);
    rig_core_init(&core, &board.port);
    sim_board_add_trigger_hook(
        &board,
        [](void* u, const sim_trigger_info* info) {
          static_cast<SimRig*>(u)->pulses.push_back(*info);
        },
        this);
  }
  SimRig(const SimRig&) = delete;
  SimRig& operator=(const SimRig&) = delete;

  // Runs the virtual clock (polling every 200 us) for `ms` milliseconds.
  void run_ms(double ms) {
    sim_board_run(&board, static_cast<uint64_t>(ms * 1000.0), &SimRig::poll, this, 200);
  }
  // Runs until an event of `type` arrives (true) or `max_ms` passed (false).
  bool run_until_event(rig_event_type type, double max_ms = 60000.0) {
    for (double t = 0; t < max_ms; t += 1.0) {
      size_t before = events.size();
      run_ms(1.0);
      for (size_t i = before; i < events.size(); ++i) {
        if (events[i].type == type) return true;
      }
    }
    return false;
  }
  // Runs until the core is neither moving, homing nor triggering.
  bool run_until_idle(double max_ms = 60000.0) {
    for (double t = 0; t < max_ms; t += 1.0) {
      run_ms(1.0);
      if (!rig_core_busy(&core)) return true;
    }
    return false;
  }
  const rig_event* last(rig_event_type type) const {
    for (auto it = events.rbegin(); it != events.rend(); ++it) {
      if (it->type == type) return &*it;
    }
    return nullptr;
  }
  rig_status status() const {
    rig_status s;
    rig_core_status(&core, &s);
    return s;
  }
  bool home_both() {
    if (rig_core_home(&core, 0x3) != RIG_OK) return false;
    return run_until_idle() && status().axis[0].homed && status().axis[1].homed;
  }
  rig_result move(int32_t psi, int32_t phi, bool relative = false, uint8_t mask = 0x3,
                  bool trigger = false) {
    rig_move_request r{};
    r.axis_mask = mask;
    r.relative = relative;
    r.trigger_when_settled = trigger;
    r.counts[0] = psi;
    r.counts[1] = phi;
    return rig_core_move(&core, &r);
  }
  void set(uint16_t field, uint8_t axis, int32_t value) {
    const char* why = nullptr;
    if (rig_core_config_set(&core, field, axis, value, &why) != RIG_CONFIG_OK) {
      throw std::runtime_error(std::string("config set failed: ") + (why ? why : "?"));
    }
  }
  // True table angle expressed in counts from the index.
  double true_counts(uint8_t axis) const {
    return sim_board_true_counts(&board, axis, board.axis[axis].angle_deg);
  }
  static int32_t counts_of_deg(double deg) { return static_cast<int32_t>(deg / 360.0 * 8388608.0); }

  sim_board board{};
  rig_core core{};
  std::vector<rig_event> events;
  std::vector<sim_trigger_info> pulses;

 private:
  static void poll(void* user) {
    auto* self = static_cast<SimRig*>(user);
    rig_core_poll(&self->core, self->board.port.ticks_now(self->board.port.ctx));
    rig_event e;
    while (rig_core_next_event(&self->core, &e)) self->events.push_back(e);
  }
};

}  // namespace goniocal::firmware_test
