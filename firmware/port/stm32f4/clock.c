/* System clock set-up (RM0090 section 6). */
#include "clock.h"

#include <stdbool.h>

#include "board.h"
#include "stm32f405_regs.h"

/* HSE start-up takes a few ms; ST's own limit is 100 ms. At 16 MHz HSI one poll iteration costs
 * 6..8 cycles, so this bound is 150..200 ms: above ST's limit, and short enough that a board
 * without a working crystal (or QEMU) is up on HSI quickly. */
enum { READY_POLL_LIMIT = 400000 };

/* VCO input 2 MHz (RM0090 recommends 2 MHz to limit PLL jitter), VCO 336 MHz,
 * SYSCLK = VCO/2 = 168 MHz, 48 MHz domain = VCO/7. */
enum { PLL_INPUT_HZ = 2000000, PLL_N = 168, PLL_P_DIV2 = 0, PLL_Q = 7, FLASH_WAIT_STATES_168MHZ = 5 };

static clock_tree tree = {CLOCK_SOURCE_HSI, BOARD_HSI_HZ, BOARD_HSI_HZ, BOARD_HSI_HZ};

static bool wait_for(volatile uint32_t *reg, uint32_t mask, uint32_t value) {
  for (uint32_t i = 0; i < READY_POLL_LIMIT; ++i) {
    if ((*reg & mask) == value) return true;
  }
  return false;
}

static void fall_back_to_hsi(void) {
  RCC->CR &= ~(RCC_CR_PLLON | RCC_CR_HSEON);
  tree = (clock_tree){CLOCK_SOURCE_HSI, BOARD_HSI_HZ, BOARD_HSI_HZ, BOARD_HSI_HZ};
}

void clock_init(void) {
  RCC->APB1ENR |= RCC_APB1ENR_PWREN;
  PWR->CR |= PWR_CR_VOS; /* voltage scale 1, needed above 144 MHz */

  RCC->CR |= RCC_CR_HSEON;
  if (!wait_for(&RCC->CR, RCC_CR_HSERDY, RCC_CR_HSERDY)) {
    fall_back_to_hsi();
    return;
  }

  const uint32_t pll_m = BOARD_HSE_HZ / PLL_INPUT_HZ;
  RCC->PLLCFGR = pll_m | ((uint32_t)PLL_N << 6) | ((uint32_t)PLL_P_DIV2 << 16) |
                 RCC_PLLCFGR_PLLSRC_HSE | ((uint32_t)PLL_Q << 24);
  RCC->CFGR = (RCC->CFGR & ~(0xFFFFu << 4)) | RCC_CFGR_PPRE1_DIV4 | RCC_CFGR_PPRE2_DIV2;
  RCC->CR |= RCC_CR_PLLON;
  if (!wait_for(&RCC->CR, RCC_CR_PLLRDY, RCC_CR_PLLRDY)) {
    fall_back_to_hsi();
    return;
  }

  FLASH_IF->ACR = FLASH_ACR_LATENCY(FLASH_WAIT_STATES_168MHZ) | FLASH_ACR_PRFTEN |
                  FLASH_ACR_ICEN | FLASH_ACR_DCEN;
  RCC->CFGR = (RCC->CFGR & ~RCC_CFGR_SW_MASK) | RCC_CFGR_SW_PLL;
  if (!wait_for(&RCC->CFGR, RCC_CFGR_SWS_MASK, RCC_CFGR_SWS_PLL)) {
    RCC->CFGR &= ~RCC_CFGR_SW_MASK;
    fall_back_to_hsi();
    return;
  }
  tree = (clock_tree){CLOCK_SOURCE_PLL_HSE, BOARD_SYSCLK_HZ, BOARD_SYSCLK_HZ / 4u,
                      BOARD_SYSCLK_HZ / 2u};
}

const clock_tree *clock_get(void) { return &tree; }

uint32_t clock_apb1_timer_hz(void) {
  return tree.apb1_hz == tree.sysclk_hz ? tree.apb1_hz : 2u * tree.apb1_hz;
}

uint32_t clock_apb2_timer_hz(void) {
  return tree.apb2_hz == tree.sysclk_hz ? tree.apb2_hz : 2u * tree.apb2_hz;
}
