/* The simulated table: one axis = stepper + gear + compliant frame + encoder + switches.
 *
 * The motor turns by whole microsteps; the gear adds a periodic error; the table follows the
 * gear output through a spring-damper (so it lags while accelerating and rings when a move
 * stops); the encoder quantises the table angle (plus a small periodic error of its own) and
 * has one index count per revolution; limit switches sit at fixed table angles. Angles are
 * degrees, time seconds. C11, no heap. */
#ifndef GONIOCAL_SIM_PLANT_H
#define GONIOCAL_SIM_PLANT_H

#include <stdbool.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

typedef struct sim_axis_params {
  double steps_per_rev;        /* microsteps per table revolution (200 x 64 x 180) */
  double counts_per_rev;       /* encoder counts per revolution (2^23) */
  double natural_hz;           /* resonance of the frame on the gear */
  double damping_ratio;        /* of that resonance: small = long ringing */
  double gear_error_arcsec;    /* amplitude of the gear's periodic error */
  double gear_error_period_deg;
  double encoder_error_counts; /* amplitude of the encoder's own periodic error */
  double encoder_error_period_deg;
  double index_deg;            /* table angle of the index mark */
  double limit_neg_deg, limit_pos_deg; /* limit switches trip beyond these angles */
  double start_deg;            /* table angle at power-up */
  int32_t encoder_offset;      /* raw count at table angle 0 (a counter starts anywhere) */
} sim_axis_params;

typedef struct sim_axis {
  sim_axis_params p;
  int64_t motor_steps;   /* microsteps taken since power-up */
  double motor_offset_deg; /* gear output angle at motor_steps = 0 */
  double angle_deg;      /* true table angle */
  double velocity_dps;
  bool direction_positive;
  bool enabled;
  bool stalled;          /* fault injection: the motor ignores steps */
  bool encoder_dropout;  /* fault injection: the count freezes */
  int32_t count;         /* current raw encoder count */
  int32_t index_count;   /* raw count that carries the index */
} sim_axis;

void sim_axis_params_default(sim_axis_params* params, int axis);
void sim_axis_init(sim_axis* axis, const sim_axis_params* params);
/* One microstep in the current direction (ignored when stalled or disabled). */
void sim_axis_step(sim_axis* axis);
/* Integrate the frame over dt seconds; returns true when the count crossed onto the index
 * count (the index pulse), the caller then reports axis->index_count. */
bool sim_axis_advance(sim_axis* axis, double dt);
/* Gear output angle the motor's steps ask for (degrees, with the gear's periodic error). */
double sim_axis_drive_deg(const sim_axis* axis);
bool sim_axis_limit_neg(const sim_axis* axis);
bool sim_axis_limit_pos(const sim_axis* axis);

#ifdef __cplusplus
}
#endif

#endif
