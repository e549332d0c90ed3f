/* Quadrature encoders on the two 32-bit timers in encoder mode (TIM2 psi, TIM5 phi). CH3
 * captures the count at each index pulse; CH4 captures it at the trigger edge (the trigger output
 * is wired back to both CH4 inputs), so both axes are latched by hardware at the same instant. */
#ifndef GONIOCAL_ENCODER_H
#define GONIOCAL_ENCODER_H

#include <stdint.h>

typedef void (*encoder_index_handler)(uint8_t axis, int32_t count_at_index);
typedef void (*encoder_latch_handler)(int32_t count_psi, int32_t count_phi);

void encoder_init(encoder_index_handler on_index, encoder_latch_handler on_latch);
/* [ISR] The live count (the 32-bit counter, read as signed). */
int32_t encoder_count(uint8_t axis);

#endif
