/* The latched alarm: one path for every fault, and the checks that run on every poll. */
#include "core_internal.h"

bool rig_safety_faulted(const rig_core* core) { return core->fault != RIG_FAULT_NONE; }

void rig_safety_fault(rig_core* core, rig_fault fault, uint8_t axis) {
  if (rig_safety_faulted(core)) return; /* the first cause is the one a person must see */
  core->fault = (uint8_t)fault;
  core->fault_axis = axis;
  const rig_port* port = core->port;
  const bool power_off = fault == RIG_FAULT_ESTOP || fault == RIG_FAULT_DRIVER;
  for (uint8_t a = 0; a < RIG_AXIS_COUNT; ++a) {
    if (power_off || fault == RIG_FAULT_LIMIT) {
      rig_profile_halt(&core->axis[a].profile, port);
    } else {
      rig_profile_request_stop(&core->axis[a].profile); /* stop, then hold (drivers stay on) */
    }
    if (power_off) port->axis_enable(port->ctx, a, false);
  }
  rig_homing_abort(core);
  rig_motion_abort(core);
  rig_trigger_abort(core);
  rig_event event;
  rig_event_prepare(core, &event, RIG_EVENT_FAULT);
  event.fault = (uint8_t)fault;
  event.axis_mask = (uint8_t)(axis < RIG_AXIS_COUNT ? 1u << axis : 0u);
  rig_event_push(core, &event);
}

void rig_core_raise_fault(rig_core* core, rig_fault fault, uint8_t axis) {
  rig_safety_fault(core, fault, axis);
}

void rig_safety_poll(rig_core* core) {
  const rig_port* port = core->port;
  const uint32_t inputs = port->read_inputs(port->ctx);
  if (inputs & RIG_INPUT_ESTOP) rig_safety_fault(core, RIG_FAULT_ESTOP, 0xff);
  for (uint8_t axis = 0; axis < RIG_AXIS_COUNT; ++axis) {
    rig_profile* profile = &core->axis[axis].profile;
    if (inputs & RIG_INPUT_DRIVER_FAULT(axis)) rig_safety_fault(core, RIG_FAULT_DRIVER, axis);
    if (profile->halted && core->axis[axis].home_phase == RIG_HOME_NONE) {
      /* The step tick froze this axis on an input (homing handles its own limits). */
      profile->halted = 0;
      const uint32_t why = profile->halt_input;
      rig_fault fault = (why & RIG_INPUT_ESTOP)               ? RIG_FAULT_ESTOP
                        : (why & RIG_INPUT_DRIVER_FAULT(axis)) ? RIG_FAULT_DRIVER
                                                               : RIG_FAULT_LIMIT;
      rig_safety_fault(core, fault, fault == RIG_FAULT_ESTOP ? 0xff : axis);
    }
  }
  if (core->config.heartbeat_timeout > 0 && rig_motion_busy(core) &&
      core->now - core->last_host_frame > rig_ms_to_ticks(core, core->config.heartbeat_timeout)) {
    rig_safety_fault(core, RIG_FAULT_HEARTBEAT, 0xff);
  }
}

void rig_core_host_alive(rig_core* core) {
  core->last_host_frame = core->now;
}

rig_result rig_core_clear_fault(rig_core* core) {
  if (!rig_safety_faulted(core)) return RIG_OK;
  const rig_port* port = core->port;
  const uint32_t inputs = port->read_inputs(port->ctx);
  uint32_t blocking = RIG_INPUT_ESTOP;
  for (uint8_t axis = 0; axis < RIG_AXIS_COUNT; ++axis) blocking |= RIG_INPUT_DRIVER_FAULT(axis);
  if (inputs & blocking) return RIG_ERR_CONDITION_ACTIVE;
  for (uint8_t axis = 0; axis < RIG_AXIS_COUNT; ++axis) {
    if (core->axis[axis].profile.active) return RIG_ERR_BUSY; /* still braking */
  }
  const rig_fault fault = (rig_fault)core->fault;
  const bool position_doubtful = fault == RIG_FAULT_ESTOP || fault == RIG_FAULT_DRIVER ||
                                 fault == RIG_FAULT_STALL || fault == RIG_FAULT_FOLLOWING_ERROR ||
                                 fault == RIG_FAULT_WATCHDOG_RESET;
  for (uint8_t axis = 0; axis < RIG_AXIS_COUNT; ++axis) {
    rig_axis* a = &core->axis[axis];
    a->profile.halted = 0;
    if (position_doubtful) a->homed = 0;
    port->axis_enable(port->ctx, axis, true);
    rig_motion_resync(core, axis);
  }
  core->fault = RIG_FAULT_NONE;
  core->fault_axis = 0xff;
  core->last_host_frame = core->now;
  return RIG_OK;
}
