/* The camera trigger: pulse from the port's timer, counts latched at the edge, exposure
 * confirmed from the exposure-active input, then one TRIGGERED event.
 *
 *   IDLE --fire--> WAIT_EDGE --edge ISR--> WAIT_EXPOSURE --exposure ISR--> IDLE (+TRIGGERED)
 * WAIT_EDGE times out after delay + width + 100 ms (TRIGGER_LOST: the port's timer failed);
 * WAIT_EXPOSURE after EXPOSURE_TIMEOUT (EXPOSURE fault); EXPOSURE_TIMEOUT = 0 skips it. */
#include "core_internal.h"

#define EDGE_MARGIN_MS 100

void rig_trigger_fire(rig_core* core, uint32_t settle_time_us, uint8_t corrections) {
  rig_trigger* t = &core->trigger;
  const rig_port* port = core->port;
  const uint32_t us = port->tick_hz / 1000000u ? port->tick_hz / 1000000u : 1u;
  const uint32_t delay = (uint32_t)core->config.trigger_delay * us;
  const uint32_t width = (uint32_t)core->config.trigger_width * us;
  t->edge_seen = 0;
  t->exposure_seen = 0;
  t->settle_time_us = settle_time_us;
  t->corrections = corrections;
  t->deadline = core->now + delay + width + rig_ms_to_ticks(core, EDGE_MARGIN_MS);
  t->phase = RIG_TRIGGER_WAIT_EDGE;
  port->trigger_fire(port->ctx, delay, width);
}

void rig_trigger_abort(rig_core* core) { core->trigger.phase = RIG_TRIGGER_IDLE; }

bool rig_core_busy(const rig_core* core) {
  return rig_motion_busy(core) || core->trigger.phase != RIG_TRIGGER_IDLE;
}

rig_result rig_core_trigger(rig_core* core) {
  if (rig_safety_faulted(core)) return RIG_ERR_FAULTED;
  if (rig_motion_busy(core) || core->trigger.phase != RIG_TRIGGER_IDLE) return RIG_ERR_BUSY;
  bool settled = true;
  for (uint8_t axis = 0; axis < RIG_AXIS_COUNT; ++axis) {
    if (core->axis[axis].phase != RIG_AXIS_SETTLED) settled = false;
  }
  rig_trigger_fire(core, settled ? core->settle_time_us : 0, settled ? core->settle_corrections : 0);
  return RIG_OK;
}

void rig_core_trigger_edge(rig_core* core, uint32_t tick, int32_t count_psi, int32_t count_phi) {
  rig_trigger* t = &core->trigger;
  if (t->phase != RIG_TRIGGER_WAIT_EDGE || t->edge_seen) return;
  t->edge_tick = tick;
  t->edge_count[RIG_AXIS_PSI] = count_psi;
  t->edge_count[RIG_AXIS_PHI] = count_phi;
  t->edge_seen = 1;
}

void rig_core_exposure_edge(rig_core* core, uint32_t tick, bool active) {
  (void)tick;
  rig_trigger* t = &core->trigger;
  if (active && t->phase != RIG_TRIGGER_IDLE) t->exposure_seen = 1;
}

static void report(rig_core* core) {
  rig_trigger* t = &core->trigger;
  ++t->count;
  rig_event event;
  rig_event_prepare(core, &event, RIG_EVENT_TRIGGERED);
  event.timestamp = t->edge_time;
  event.settle_time_us = t->settle_time_us;
  event.corrections = t->corrections;
  for (uint8_t axis = 0; axis < RIG_AXIS_COUNT; ++axis) {
    event.position[axis] = (int32_t)((uint32_t)t->edge_count[axis] -
                                     (uint32_t)core->axis[axis].encoder_zero);
  }
  t->phase = RIG_TRIGGER_IDLE;
  rig_event_push(core, &event);
}

void rig_trigger_poll(rig_core* core) {
  rig_trigger* t = &core->trigger;
  switch ((rig_trigger_phase)t->phase) {
    case RIG_TRIGGER_IDLE:
      break;
    case RIG_TRIGGER_WAIT_EDGE:
      if (t->edge_seen) {
        /* Extend the 32-bit edge tick by its distance back from now. */
        t->edge_time = core->now - (uint32_t)(core->last_tick - t->edge_tick);
        if (core->config.exposure_timeout == 0) {
          report(core);
        } else {
          t->phase = RIG_TRIGGER_WAIT_EXPOSURE;
          t->deadline = t->edge_time + rig_ms_to_ticks(core, core->config.exposure_timeout);
        }
      } else if (core->now > t->deadline) {
        rig_safety_fault(core, RIG_FAULT_TRIGGER_LOST, 0xff);
      }
      break;
    case RIG_TRIGGER_WAIT_EXPOSURE:
      if (t->exposure_seen) {
        report(core);
      } else if (core->now > t->deadline) {
        rig_safety_fault(core, RIG_FAULT_EXPOSURE, 0xff);
      }
      break;
  }
}
