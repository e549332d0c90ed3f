/* Startup: the vector table and the reset handler (RM0090 table 61; Cortex-M4 exception model). */
#include <stdint.h>

#include "bootloader.h"
#include "stm32f405_regs.h"

int main(void);

/* Symbols from stm32f405.ld. */
extern uint32_t _estack;
extern uint32_t _sidata, _sdata, _edata, _sbss, _ebss;

void reset_handler(void);
void default_handler(void);

/* Handlers live in the driver files; one whose driver is not linked falls back to the default. */
#define HANDLER(name) void name(void) __attribute__((weak, alias("default_handler")))
HANDLER(hard_fault_handler);
HANDLER(bus_fault_handler);
HANDLER(systick_handler);
HANDLER(usart1_irq_handler);
HANDLER(tim1_brk_tim9_irq_handler);
HANDLER(tim2_irq_handler);
HANDLER(tim5_irq_handler);
HANDLER(tim7_irq_handler);
HANDLER(exti9_5_irq_handler);
HANDLER(exti15_10_irq_handler);

typedef void (*vector)(void);

enum { CORE_VECTORS = 16, VECTOR_COUNT = CORE_VECTORS + IRQ_COUNT };
#define IRQ_VECTOR(irq) [CORE_VECTORS + (irq)]

/* Every slot defaults to default_handler; the ones this port serves are overridden below. */
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Woverride-init"
__attribute__((section(".isr_vector"), used)) const vector vector_table[VECTOR_COUNT] = {
    [1 ... VECTOR_COUNT - 1] = default_handler,
    [0] = (vector)(uintptr_t)&_estack,
    [1] = reset_handler,
    [3] = hard_fault_handler,
    [4] = hard_fault_handler, /* MemManage and UsageFault are not enabled separately */
    [5] = bus_fault_handler,  /* enabled by the unique-id probe, see unique_id.c */
    [6] = hard_fault_handler,
    [15] = systick_handler,
    IRQ_VECTOR(IRQ_USART1) = usart1_irq_handler,
    IRQ_VECTOR(IRQ_TIM1_BRK_TIM9) = tim1_brk_tim9_irq_handler,
    IRQ_VECTOR(IRQ_TIM2) = tim2_irq_handler,
    IRQ_VECTOR(IRQ_TIM5) = tim5_irq_handler,
    IRQ_VECTOR(IRQ_TIM7) = tim7_irq_handler,
    IRQ_VECTOR(IRQ_EXTI9_5) = exti9_5_irq_handler,
    IRQ_VECTOR(IRQ_EXTI15_10) = exti15_10_irq_handler,
};
#pragma GCC diagnostic pop

void reset_handler(void) {
  /* Before anything touches RAM: a pending request to enter ST's ROM bootloader. */
  bootloader_enter_if_requested();

  SCB->CPACR |= SCB_CPACR_CP10_CP11_FULL; /* the FPU, before any float instruction */
  __asm volatile("dsb\n isb" ::: "memory");

  for (uint32_t *src = &_sidata, *dst = &_sdata; dst < &_edata;) *dst++ = *src++;
  for (uint32_t *dst = &_sbss; dst < &_ebss;) *dst++ = 0;
  SCB->VTOR = (uint32_t)(uintptr_t)vector_table;

  main();
  for (;;) {
  }
}

/* An interrupt nobody enabled: a bug. Reset rather than run on in an unknown state; the reset
 * cause (software reset) is reported at the next boot. */
void default_handler(void) {
  SCB->AIRCR = SCB_AIRCR_VECTKEY | SCB_AIRCR_SYSRESETREQ;
  for (;;) {
  }
}
