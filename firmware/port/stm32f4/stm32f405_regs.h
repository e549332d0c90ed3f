/* STM32F405 register map: only the peripherals this port drives, names as in RM0090 and the
 * Cortex-M4 generic user guide. Written for goniocal; no vendor header is used. */
#ifndef GONIOCAL_STM32F405_REGS_H
#define GONIOCAL_STM32F405_REGS_H

#include <stdint.h>

#define REG volatile uint32_t

/* ---- Cortex-M4 core ---------------------------------------------------------------------- */
typedef struct {
  REG CPUID, ICSR, VTOR, AIRCR, SCR, CCR;
  volatile uint8_t SHP[12];
  REG SHCSR, CFSR, HFSR, DFSR, MMFAR, BFAR, AFSR;
  REG PFR[2], DFR, ADR, MMFR[4], ISAR[5];
  REG reserved0[5];
  REG CPACR;
} scb_regs;

typedef struct {
  REG CTRL, LOAD, VAL, CALIB;
} systick_regs;

typedef struct {
  REG ISER[8];
  REG reserved0[24];
  REG ICER[8];
  REG reserved1[24];
  REG ISPR[8];
  REG reserved2[24];
  REG ICPR[8];
  REG reserved3[24];
  REG IABR[8];
  REG reserved4[56];
  volatile uint8_t IP[240];
} nvic_regs;

#define SCB ((scb_regs *)0xE000ED00u)
#define SYSTICK ((systick_regs *)0xE000E010u)
#define NVIC ((nvic_regs *)0xE000E100u)
#define DBGMCU_IDCODE (*(REG *)0xE0042000u)

#define SCB_AIRCR_VECTKEY (0x05FAu << 16)
#define SCB_AIRCR_SYSRESETREQ (1u << 2)
#define SCB_CPACR_CP10_CP11_FULL (0xFu << 20)
#define SYSTICK_CTRL_ENABLE (1u << 0)
#define SYSTICK_CTRL_TICKINT (1u << 1)
#define SYSTICK_CTRL_CLKSOURCE (1u << 2)
#define SYSTICK_CTRL_COUNTFLAG (1u << 16)

/* ---- Reset and clock control, flash interface, power ------------------------------------ */
typedef struct {
  REG CR, PLLCFGR, CFGR, CIR, AHB1RSTR, AHB2RSTR, AHB3RSTR, reserved0;
  REG APB1RSTR, APB2RSTR, reserved1[2];
  REG AHB1ENR, AHB2ENR, AHB3ENR, reserved2;
  REG APB1ENR, APB2ENR, reserved3[2];
  REG AHB1LPENR, AHB2LPENR, AHB3LPENR, reserved4;
  REG APB1LPENR, APB2LPENR, reserved5[2];
  REG BDCR, CSR, reserved6[2];
  REG SSCGR, PLLI2SCFGR;
} rcc_regs;

typedef struct {
  REG ACR, KEYR, OPTKEYR, SR, CR, OPTCR;
} flash_regs;

typedef struct {
  REG CR, CSR;
} pwr_regs;

#define RCC ((rcc_regs *)0x40023800u)
#define FLASH_IF ((flash_regs *)0x40023C00u)
#define PWR ((pwr_regs *)0x40007000u)

#define RCC_CR_HSION (1u << 0)
#define RCC_CR_HSIRDY (1u << 1)
#define RCC_CR_HSEON (1u << 16)
#define RCC_CR_HSERDY (1u << 17)
#define RCC_CR_PLLON (1u << 24)
#define RCC_CR_PLLRDY (1u << 25)
#define RCC_PLLCFGR_PLLSRC_HSE (1u << 22)
#define RCC_CFGR_SW_MASK (3u << 0)
#define RCC_CFGR_SW_PLL (2u << 0)
#define RCC_CFGR_SWS_MASK (3u << 2)
#define RCC_CFGR_SWS_PLL (2u << 2)
#define RCC_CFGR_PPRE1_DIV4 (5u << 10)
#define RCC_CFGR_PPRE2_DIV2 (4u << 13)
#define RCC_CSR_RMVF (1u << 24)
#define RCC_CSR_BORRSTF (1u << 25)
#define RCC_CSR_PINRSTF (1u << 26)
#define RCC_CSR_PORRSTF (1u << 27)
#define RCC_CSR_SFTRSTF (1u << 28)
#define RCC_CSR_IWDGRSTF (1u << 29)
#define RCC_CSR_WWDGRSTF (1u << 30)
#define RCC_CSR_LPWRRSTF (1u << 31)

#define RCC_AHB1ENR_GPIOEN(port_index) (1u << (port_index))
#define RCC_APB1ENR_TIM2EN (1u << 0)
#define RCC_APB1ENR_TIM3EN (1u << 1)
#define RCC_APB1ENR_TIM4EN (1u << 2)
#define RCC_APB1ENR_TIM5EN (1u << 3)
#define RCC_APB1ENR_TIM7EN (1u << 5)
#define RCC_APB1ENR_PWREN (1u << 28)
#define RCC_APB2ENR_TIM1EN (1u << 0)
#define RCC_APB2ENR_USART1EN (1u << 4)
#define RCC_APB2ENR_SYSCFGEN (1u << 14)
#define RCC_APB2ENR_TIM9EN (1u << 16)

#define FLASH_ACR_LATENCY(ws) ((uint32_t)(ws) << 0)
#define FLASH_ACR_PRFTEN (1u << 8)
#define FLASH_ACR_ICEN (1u << 9)
#define FLASH_ACR_DCEN (1u << 10)
#define PWR_CR_VOS (1u << 14)

/* ---- GPIO, SYSCFG, EXTI ------------------------------------------------------------------ */
typedef struct {
  REG MODER, OTYPER, OSPEEDR, PUPDR, IDR, ODR, BSRR, LCKR, AFR[2];
} gpio_regs;

typedef struct {
  REG MEMRMP, PMC, EXTICR[4], reserved0[2], CMPCR;
} syscfg_regs;

typedef struct {
  REG IMR, EMR, RTSR, FTSR, SWIER, PR;
} exti_regs;

#define GPIO_PORT(index) ((gpio_regs *)(0x40020000u + 0x400u * (uint32_t)(index)))
#define SYSCFG ((syscfg_regs *)0x40013800u)
#define EXTI ((exti_regs *)0x40013C00u)
#define SYSCFG_MEMRMP_SYSTEM_FLASH 1u

/* ---- USART ------------------------------------------------------------------------------- */
typedef struct {
  REG SR, DR, BRR, CR1, CR2, CR3, GTPR;
} usart_regs;

#define USART1 ((usart_regs *)0x40011000u)
#define USART_SR_ORE (1u << 3)
#define USART_SR_RXNE (1u << 5)
#define USART_SR_TC (1u << 6)
#define USART_SR_TXE (1u << 7)
#define USART_SR_ERRORS (0xFu) /* PE, FE, NF, ORE */
#define USART_CR1_RE (1u << 2)
#define USART_CR1_TE (1u << 3)
#define USART_CR1_RXNEIE (1u << 5)
#define USART_CR1_TXEIE (1u << 7)
#define USART_CR1_UE (1u << 13)

/* ---- Timers (TIM1..TIM14 share this layout; fields a timer lacks read as zero) ----------- */
typedef struct {
  REG CR1, CR2, SMCR, DIER, SR, EGR, CCMR1, CCMR2, CCER, CNT, PSC, ARR, RCR;
  REG CCR1, CCR2, CCR3, CCR4; /* named as the reference manual, like TIM_SR_CCIF(ch): from 1 */
  REG BDTR, DCR, DMAR, OR;
} tim_regs;

#define TIM1 ((tim_regs *)0x40010000u)
#define TIM2 ((tim_regs *)0x40000000u)
#define TIM3 ((tim_regs *)0x40000400u)
#define TIM4 ((tim_regs *)0x40000800u)
#define TIM5 ((tim_regs *)0x40000C00u)
#define TIM7 ((tim_regs *)0x40001400u)
#define TIM9 ((tim_regs *)0x40014000u)

#define TIM_CR1_CEN (1u << 0)
#define TIM_CR1_URS (1u << 2)
#define TIM_CR1_OPM (1u << 3)
#define TIM_CR1_ARPE (1u << 7)
#define TIM_SMCR_SMS_ENCODER3 (3u << 0)
#define TIM_DIER_UIE (1u << 0)
#define TIM_DIER_CCIE(ch) (1u << (ch)) /* ch = 1..4 */
#define TIM_SR_UIF (1u << 0)
#define TIM_SR_CCIF(ch) (1u << (ch))
#define TIM_SR_CCOF(ch) (1u << ((ch) + 8u))
#define TIM_EGR_UG (1u << 0)
#define TIM_CCER_CCE(ch) (1u << (4u * ((ch)-1u)))
#define TIM_CCER_CCP(ch) (1u << (4u * ((ch)-1u) + 1u))
#define TIM_CCER_CCNP(ch) (1u << (4u * ((ch)-1u) + 3u))
#define TIM_BDTR_MOE (1u << 15)
/* One capture/compare channel's byte in CCMR1/CCMR2. */
#define TIM_CCMR_CCS_OUTPUT 0u
#define TIM_CCMR_CCS_INPUT_TI 1u /* CCx input mapped on its own TIx */
#define TIM_CCMR_OCPE (1u << 3)
#define TIM_CCMR_OCM_PWM2 (7u << 4)
#define TIM_CCMR_OCM_PWM1 (6u << 4)
#define TIM_CCMR_ICF(n) ((uint32_t)(n) << 4)

/* ---- Independent watchdog ----------------------------------------------------------------- */
typedef struct {
  REG KR, PR, RLR, SR;
} iwdg_regs;

#define IWDG ((iwdg_regs *)0x40003000u)
#define IWDG_KEY_RELOAD 0xAAAAu
#define IWDG_KEY_ACCESS 0x5555u
#define IWDG_KEY_START 0xCCCCu

/* ---- Interrupt numbers used by this port (RM0090 table 61) -------------------------------- */
enum {
  IRQ_EXTI0 = 6,
  IRQ_EXTI9_5 = 23,
  IRQ_TIM1_BRK_TIM9 = 24,
  IRQ_TIM1_CC = 27,
  IRQ_TIM2 = 28,
  IRQ_TIM3 = 29,
  IRQ_TIM4 = 30,
  IRQ_USART1 = 37,
  IRQ_EXTI15_10 = 40,
  IRQ_TIM5 = 50,
  IRQ_TIM7 = 55,
  IRQ_COUNT = 82
};

static inline void nvic_enable(uint32_t irq, uint8_t priority) {
  NVIC->IP[irq] = (uint8_t)(priority << 4); /* the F4 implements the top four priority bits */
  NVIC->ISER[irq >> 5] = 1u << (irq & 31u);
}

static inline void nvic_disable(uint32_t irq) { NVIC->ICER[irq >> 5] = 1u << (irq & 31u); }

static inline uint32_t irq_save(void) {
  uint32_t primask;
  __asm volatile("mrs %0, primask\n cpsid i" : "=r"(primask)::"memory");
  return primask;
}

static inline void irq_restore(uint32_t primask) {
  __asm volatile("msr primask, %0" ::"r"(primask) : "memory");
}

#undef REG
#endif
