/* The hardware contract: what a port (stm32f4, sim, a unit-test port) provides to the core.
 *
 * The portable core (firmware/core/) never touches hardware. It sees the board only through one
 * `rig_port` table of function pointers that the port fills in (a `static const rig_port` on
 * the MCU; a table over a simulated plant in the emulator; a scripted table in unit tests).
 * In the other direction the port calls the core's entry points and ISR hooks declared in
 * `rig/firmware.h`.
 *
 * Conventions for every function below
 *   - `ctx` is the port's own pointer (`rig_port.ctx`), passed back unchanged.
 *   - Axes are numbered 0 = psi (outer frame, horizontal axis), 1 = phi (inner frame, vertical
 *     axis); RIG_AXIS_COUNT is 2.
 *   - "positive" direction means: stepping with direction = positive increases the encoder
 *     count of that axis. The port (board wiring, polarity settings) guarantees this.
 *   - [ISR]  may be called from the step-tick ISR or another ISR hook: must not block and must
 *            finish within a few hundred CPU cycles.
 *   - [MAIN] called only from the main loop (rig_firmware_poll), never from an ISR.
 *   - Nothing here may block waiting for hardware (no busy-waits on flags in steady state).
 */
#ifndef GONIOCAL_PORT_PORT_H
#define GONIOCAL_PORT_PORT_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

#define RIG_AXIS_COUNT 2u
#define RIG_AXIS_PSI 0u /* outer frame, horizontal axis */
#define RIG_AXIS_PHI 1u /* inner frame, vertical axis */

/* Digital inputs as returned by `read_inputs`: bit set = condition ACTIVE (the port applies the
 * electrical polarity: normally-closed switches read 1 when open, i.e. when tripped). */
#define RIG_INPUT_LIMIT_NEG(axis) (1u << (2u * (axis)))      /* bit 0 psi, bit 2 phi */
#define RIG_INPUT_LIMIT_POS(axis) (1u << (2u * (axis) + 1u)) /* bit 1 psi, bit 3 phi */
#define RIG_INPUT_DRIVER_FAULT(axis) (1u << (4u + (axis)))   /* bit 4 psi, bit 5 phi */
#define RIG_INPUT_ESTOP (1u << 6)                            /* E-stop chain open */
#define RIG_INPUT_EXPOSURE (1u << 7)                         /* camera exposure-active line */

/* Why the MCU last reset; read once at boot. A watchdog reset is latched as a fault. */
typedef enum rig_reset_cause {
  RIG_RESET_POWER_ON = 0,
  RIG_RESET_PIN = 1,      /* reset button / debugger / host DTR */
  RIG_RESET_SOFTWARE = 2, /* requested by firmware (e.g. after leaving the bootloader) */
  RIG_RESET_WATCHDOG = 3, /* independent or window watchdog expired: latched as a fault */
  RIG_RESET_BROWN_OUT = 4,
  RIG_RESET_UNKNOWN = 5
} rig_reset_cause;

/* What the board is, reported by the identify exchange (protocol IDENTIFY reply). Strings are
 * NUL-terminated and static; longer than 16 characters they are cut on the wire. */
typedef struct rig_board_info {
  const char* board;            /* e.g. "goniocal-ctl-r1", "goniocal-sim" */
  const char* firmware_version; /* e.g. "0.1.0" (the stm32 port: from its version record) */
  const char* build_id;         /* e.g. git describe (the stm32 port: from its version record) */
  uint8_t mcu_id[12];           /* the STM32 96-bit unique id; the sim: a fixed pattern */
  uint32_t capabilities;        /* extra GP_CAP_* bits, e.g. GP_CAP_EMULATED; the core adds
                                   hardware trigger and index homing itself */
} rig_board_info;

typedef struct rig_port {
  void* ctx;

  /* ---- clock -------------------------------------------------------------------------- */
  /* Frequency of `ticks_now` in Hz. The core assumes 1'000'000 (1 us) or a multiple of 1000;
   * every duration in the configuration is converted with it. */
  uint32_t tick_hz;
  /* Rate in Hz at which the port calls rig_isr_step_tick() (a periodic hardware timer).
   * Maximum step rate per axis is step_tick_hz / 2. Recommended 100'000. */
  uint32_t step_tick_hz;
  /* [ISR] Free-running 32-bit tick counter at tick_hz; it wraps (the core only ever
   * subtracts ticks and extends them to 64 bits itself). */
  uint32_t (*ticks_now)(void* ctx);

  /* ---- stepper outputs ---------------------------------------------------------------- */
  /* [MAIN] Enable (true) or disable (false, motor free) the driver of an axis. The core keeps
   * drivers enabled while holding position; it disables them on E-stop and driver fault. */
  void (*axis_enable)(void* ctx, uint8_t axis, bool enabled);
  /* [ISR] Set the DIR output. The core calls it at least one step tick before the next step
   * pulse in that direction (direction setup time = one step tick period). */
  void (*axis_direction)(void* ctx, uint8_t axis, bool positive);
  /* [ISR] Emit one STEP pulse (rising edge now; the port ends the pulse, e.g. on the next step
   * tick or by a one-pulse timer). At most one call per axis per step tick. */
  void (*axis_step)(void* ctx, uint8_t axis);

  /* ---- encoders ----------------------------------------------------------------------- */
  /* [ISR] Current quadrature count of an axis, extended to 32 bits by the port (the core
   * differences successive reads, so wrapping at 2^32 is harmless). The port calls
   * rig_isr_encoder_index() with the count captured in hardware at each index pulse. */
  int32_t (*encoder_count)(void* ctx, uint8_t axis);

  /* ---- digital inputs ----------------------------------------------------------------- */
  /* [ISR] Levels of all RIG_INPUT_* lines, active = 1. Cheap (a GPIO read). The port may also
   * call rig_isr_safety_input() on any edge of the limit/E-stop/fault lines (EXTI) so motion
   * stops within one tick; the core also polls this every step tick while moving. */
  uint32_t (*read_inputs)(void* ctx);

  /* ---- camera trigger ----------------------------------------------------------------- */
  /* [MAIN] Start one trigger pulse from a hardware timer: the output rises `delay_ticks` after
   * this call and falls `width_ticks` later (both in tick_hz ticks, width >= 1). The port calls
   * rig_isr_trigger_edge() at the rising edge with both encoder counts captured at that edge,
   * and rig_isr_exposure_edge() on each edge of the exposure-active input. A call while a pulse
   * is still pending is never made by the core. */
  void (*trigger_fire)(void* ctx, uint32_t delay_ticks, uint32_t width_ticks);

  /* ---- serial link to the host -------------------------------------------------------- */
  /* [MAIN] Queue bytes for transmission (non-blocking, e.g. into a TX ring drained by an
   * interrupt or DMA). Returns how many bytes were accepted (0..len); the core keeps the rest
   * and offers them again on a later poll. Received bytes arrive via rig_isr_serial_rx(). */
  size_t (*serial_write)(void* ctx, const uint8_t* data, size_t len);

  /* ---- system ------------------------------------------------------------------------- */
  /* [MAIN] Refresh the watchdog. The port starts the watchdog before calling rig_firmware_init
   * (timeout >= 100 ms); the core kicks it from every poll while its state is consistent. */
  void (*watchdog_kick)(void* ctx);
  /* [MAIN] Why the MCU last reset (read once by rig_firmware_init). */
  rig_reset_cause (*reset_cause)(void* ctx);
  /* [MAIN] Status LED on/off; the core blinks patterns (slow = idle, fast = fault). */
  void (*status_led)(void* ctx, bool on);
  /* [MAIN] Leave the application and enter the serial bootloader (system memory on the
   * STM32). Does not return. The core calls it after the ENTER_BOOTLOADER response has been
   * acknowledged. NULL: not supported (the sim); the command then answers NOT_SUPPORTED. */
  void (*enter_bootloader)(void* ctx);
  /* [ISR][MAIN] Mask interrupts and return the previous mask; restore it. The core uses these
   * around short sections shared with its ISR hooks. The sim (single-threaded) may make them
   * no-ops. */
  uint32_t (*irq_save)(void* ctx);
  void (*irq_restore)(void* ctx, uint32_t saved);

  /* What the board is (for identify). */
  const rig_board_info* board;
} rig_port;

#ifdef __cplusplus
}
#endif

#endif /* GONIOCAL_PORT_PORT_H */
