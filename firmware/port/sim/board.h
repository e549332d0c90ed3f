/* The simulated controller board: a virtual clock, two plant axes, the camera trigger output
 * and exposure-active input, the safety inputs, and the rig_port table the core runs on.
 *
 * Time is virtual: nothing happens between calls. sim_board_tick() advances one step-tick
 * period (10 us): it calls the core's step-tick hook, integrates the plant, and delivers index
 * pulses, the trigger edge and exposure edges through `sim_core_hooks`. Whoever drives the
 * board (the emulator, a unit test) calls the core's poll between ticks (sim_board_run).
 *
 * The trigger output is observable: sim_board_add_trigger_hook() registers a callback that
 * runs at every rising edge with the table's TRUE angles (the emulator writes its ground-truth
 * file from it; the unattended run attaches a virtual camera to it). C11, no heap. */
#ifndef GONIOCAL_SIM_BOARD_H
#define GONIOCAL_SIM_BOARD_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include "plant.h"
#include "port/port.h"
#include "rig/core.h"

#ifdef __cplusplus
extern "C" {
#endif

#define SIM_TICK_HZ 1000000u      /* virtual clock: 1 tick = 1 us */
#define SIM_STEP_TICK_HZ 100000u  /* the step timer */
#define SIM_MAX_TRIGGER_HOOKS 4

/* How the board reaches the firmware: the ISR entry points (rig/firmware.h for a whole
 * firmware, rig/core.h's rig_core_* for one core instance in a unit test). */
typedef struct sim_core_hooks {
  void* user;
  void (*step_tick)(void* user);
  void (*index)(void* user, uint8_t axis, int32_t count_at_index);
  void (*trigger_edge)(void* user, uint32_t tick, int32_t count_psi, int32_t count_phi);
  void (*exposure_edge)(void* user, uint32_t tick, bool active);
  void (*safety_input)(void* user);
} sim_core_hooks;

/* What a trigger hook learns at each rising edge of the trigger output. */
typedef struct sim_trigger_info {
  uint32_t pulse;                    /* 1 for the first pulse since power-up */
  uint64_t tick;                     /* virtual time of the edge, SIM_TICK_HZ ticks */
  uint32_t width_ticks;              /* the pulse's width */
  double true_deg[RIG_AXIS_COUNT];   /* true table angles at the edge (psi, phi) */
  int32_t raw_count[RIG_AXIS_COUNT]; /* encoder counts the board latched (before homing zero) */
} sim_trigger_info;
typedef void (*sim_trigger_hook)(void* user, const sim_trigger_info* info);

/* Bytes the firmware transmits; returns how many were taken. */
typedef size_t (*sim_serial_out)(void* user, const uint8_t* data, size_t len);

typedef struct sim_board {
  sim_axis axis[RIG_AXIS_COUNT];
  rig_port port;
  rig_board_info info;
  sim_core_hooks hooks;
  uint64_t now; /* ticks */

  /* camera: the exposure-active line rises exposure_delay_us after the trigger edge and
   * stays up exposure_us; exposure_never models a camera that ignores the trigger. */
  uint32_t exposure_delay_us, exposure_us;
  bool exposure_never;

  bool trigger_pending, exposure_pending, exposure_active;
  uint64_t trigger_rise_at;
  uint32_t trigger_width;
  uint64_t exposure_start_at, exposure_end_at;
  uint32_t trigger_pulses;
  uint64_t last_trigger_fire; /* when the core asked, for tests */

  bool estop;
  bool driver_fault[RIG_AXIS_COUNT];
  rig_reset_cause reset_cause;
  bool led;
  uint32_t watchdog_kicks;

  sim_serial_out serial_out;
  void* serial_user;
  sim_trigger_hook trigger_hooks[SIM_MAX_TRIGGER_HOOKS];
  void* trigger_users[SIM_MAX_TRIGGER_HOOKS];
  int trigger_hook_count;
} sim_board;

void sim_board_init(sim_board* board, const sim_axis_params params[RIG_AXIS_COUNT]);
void sim_board_set_hooks(sim_board* board, const sim_core_hooks* hooks);
/* The hooks of one rig_core instance (rig_core_step_tick, rig_core_index, ...): how the core's
 * unit tests and the dispatch fuzz target wire a core to the board. The emulator wires the
 * whole firmware's rig_isr_* instead. */
void sim_board_attach_core(sim_board* board, rig_core* core);
/* Returns false when all SIM_MAX_TRIGGER_HOOKS slots are taken. */
bool sim_board_add_trigger_hook(sim_board* board, sim_trigger_hook hook, void* user);
/* One step tick (10 us of virtual time). */
void sim_board_tick(sim_board* board);
/* Run for `ticks` of virtual time, calling poll(user) every `poll_every` ticks (the main
 * loop of the firmware; 1000 = once per virtual millisecond). */
void sim_board_run(sim_board* board, uint64_t ticks, void (*poll)(void*), void* poll_user,
                   uint32_t poll_every);

/* Fault injection and inputs. */
void sim_board_set_estop(sim_board* board, bool pressed);
void sim_board_set_driver_fault(sim_board* board, uint8_t axis, bool fault);

/* Unit helpers: a true table angle in encoder counts relative to the index (what a homed
 * firmware should read there, up to quantisation and encoder error). */
double sim_board_true_counts(const sim_board* board, uint8_t axis, double angle_deg);

#ifdef __cplusplus
}
#endif

#endif
