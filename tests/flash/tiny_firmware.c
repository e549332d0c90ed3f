/* The smallest image the flasher accepts: a vector table and a reset handler that spins.
 * Built with the real cross compiler so the loaders are tested on what the toolchain emits. */
#include <stdint.h>

extern uint32_t _stack_top;
void reset_handler(void);

__attribute__((section(".vectors"), used)) const void* const vectors[2] = {&_stack_top, (const void*)reset_handler};

/* Initialised data gives the ELF a second PT_LOAD whose load address differs from its run
 * address, as every real firmware has. */
volatile uint32_t counter = 0x12345678u;

void reset_handler(void) {
  for (;;) counter++;
}
