/* The simulated axis: see plant.h. */
#include "plant.h"

#include <math.h>

#define PI 3.14159265358979323846

void sim_axis_params_default(sim_axis_params* p, int axis) {
  p->steps_per_rev = 200.0 * 64.0 * 180.0;
  p->counts_per_rev = 8388608.0;
  p->natural_hz = axis == 0 ? 18.0 : 25.0;
  p->damping_ratio = 0.04;
  p->gear_error_arcsec = 6.0;
  p->gear_error_period_deg = 2.0; /* one worm revolution of a 180:1 gear */
  p->encoder_error_counts = 0.2;
  p->encoder_error_period_deg = 360.0 / 4096.0;
  p->index_deg = axis == 0 ? 1.2345 : 2.5;
  p->limit_neg_deg = -96.0;
  p->limit_pos_deg = 96.0;
  p->start_deg = axis == 0 ? -0.4 : 0.3;
  p->encoder_offset = axis == 0 ? 123456 : -7654321;
}

static double gear_error_deg(const sim_axis_params* p, double nominal_deg) {
  if (p->gear_error_period_deg <= 0.0) return 0.0;
  return p->gear_error_arcsec / 3600.0 * sin(2.0 * PI * nominal_deg / p->gear_error_period_deg);
}

static int32_t count_at(const sim_axis* a, double angle_deg) {
  const sim_axis_params* p = &a->p;
  double counts = angle_deg / 360.0 * p->counts_per_rev;
  if (p->encoder_error_period_deg > 0.0) {
    counts += p->encoder_error_counts * sin(2.0 * PI * angle_deg / p->encoder_error_period_deg);
  }
  return (int32_t)((int64_t)floor(counts) + p->encoder_offset);
}

double sim_axis_drive_deg(const sim_axis* a) {
  const double nominal = a->motor_offset_deg + (double)a->motor_steps * 360.0 / a->p.steps_per_rev;
  return nominal + gear_error_deg(&a->p, nominal);
}

void sim_axis_init(sim_axis* a, const sim_axis_params* params) {
  a->p = *params;
  a->motor_steps = 0;
  a->motor_offset_deg = params->start_deg;
  /* The frame rests where the gear holds it. */
  a->angle_deg = sim_axis_drive_deg(a);
  a->velocity_dps = 0.0;
  a->direction_positive = true;
  a->enabled = true;
  a->stalled = false;
  a->encoder_dropout = false;
  a->count = count_at(a, a->angle_deg);
  a->index_count = count_at(a, params->index_deg);
}

void sim_axis_step(sim_axis* a) {
  if (a->stalled || !a->enabled) return;
  a->motor_steps += a->direction_positive ? 1 : -1;
}

bool sim_axis_advance(sim_axis* a, double dt) {
  const double omega = 2.0 * PI * a->p.natural_hz;
  /* A disabled motor holds nothing: the frame coasts to rest (friction ~ critical damping). */
  const double drive = a->enabled ? sim_axis_drive_deg(a) : a->angle_deg;
  const double zeta = a->enabled ? a->p.damping_ratio : 1.0;
  const double accel = omega * omega * (drive - a->angle_deg) - 2.0 * zeta * omega * a->velocity_dps;
  a->velocity_dps += accel * dt; /* semi-implicit Euler: stable for omega*dt << 1 */
  a->angle_deg += a->velocity_dps * dt;
  if (a->encoder_dropout) return false;
  const int32_t previous = a->count;
  a->count = count_at(a, a->angle_deg);
  if (a->count == previous) return false;
  /* The index is gated to one count: its edge is entering that count from either side. */
  const int32_t idx = a->index_count;
  if (previous == idx) return false;
  return a->count == idx || (previous < idx && a->count > idx) || (previous > idx && a->count < idx);
}

bool sim_axis_limit_neg(const sim_axis* a) { return a->angle_deg <= a->p.limit_neg_deg; }
bool sim_axis_limit_pos(const sim_axis* a) { return a->angle_deg >= a->p.limit_pos_deg; }
