/* Interrupt priorities in one place (0 = most urgent of the F4's 16 levels). rig/firmware.h asks
 * that the core's ISR hooks never preempt one another, except that the step tick may preempt the
 * rest: so every hook but the step tick shares one level. */
#ifndef GONIOCAL_IRQ_PRIORITY_H
#define GONIOCAL_IRQ_PRIORITY_H

enum {
  IRQ_PRIORITY_TIMEBASE = 0,   /* SysTick: one increment, far shorter than any hook */
  IRQ_PRIORITY_STEP_TICK = 1,  /* rig_isr_step_tick */
  IRQ_PRIORITY_CORE_HOOKS = 2  /* encoder index/latch, exposure, safety EXTI, USART receive */
};

#endif
