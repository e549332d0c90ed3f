/* The event queue between the state machines and the link: bounded, oldest first. */
#include "core_internal.h"

#include <string.h>

void rig_event_prepare(const rig_core* core, rig_event* event, rig_event_type type) {
  memset(event, 0, sizeof *event);
  event->type = (uint8_t)type;
  event->timestamp = core->now;
  event->trigger_count = core->trigger.count;
  for (uint8_t axis = 0; axis < RIG_AXIS_COUNT; ++axis) {
    event->position[axis] = rig_axis_encoder(core, axis);
    event->commanded[axis] =
        rig_counts_from_steps(&core->config.axis[axis], core->axis[axis].profile.position);
  }
}

void rig_event_push(rig_core* core, const rig_event* event) {
  if (core->event_count == RIG_EVENT_QUEUE) {
    /* The link is not draining (no host): keep the oldest, which include the first fault. */
    ++core->events_dropped;
    return;
  }
  core->events[(core->event_head + core->event_count) % RIG_EVENT_QUEUE] = *event;
  ++core->event_count;
}

bool rig_core_next_event(rig_core* core, rig_event* event) {
  if (core->event_count == 0) return false;
  *event = core->events[core->event_head];
  core->event_head = (uint8_t)((core->event_head + 1u) % RIG_EVENT_QUEUE);
  --core->event_count;
  return true;
}
