/* GPIO pin set-up and access (RM0090 section 8). */
#include "gpio.h"

#include "stm32f405_regs.h"

enum { MODE_INPUT = 0, MODE_OUTPUT = 1, MODE_ALTERNATE = 2 };
enum { SPEED_HIGH = 2 };

static void enable_port_clock(board_pin pin) {
  RCC->AHB1ENR |= RCC_AHB1ENR_GPIOEN(pin.port);
  (void)RCC->AHB1ENR; /* RM0090: wait two bus cycles after enabling a clock */
}

static void set_field(volatile uint32_t *reg, uint32_t pin, uint32_t width, uint32_t value) {
  uint32_t shift = pin * width;
  uint32_t mask = ((1u << width) - 1u) << shift;
  *reg = (*reg & ~mask) | ((value << shift) & mask);
}

static void configure(board_pin pin, uint32_t mode, gpio_pull pull) {
  enable_port_clock(pin);
  gpio_regs *gpio = GPIO_PORT(pin.port);
  set_field(&gpio->PUPDR, pin.pin, 2, (uint32_t)pull);
  set_field(&gpio->OSPEEDR, pin.pin, 2, SPEED_HIGH);
  set_field(&gpio->MODER, pin.pin, 2, mode);
}

void gpio_set_output(board_pin pin, bool initial_level) {
  enable_port_clock(pin);
  gpio_write(pin, initial_level); /* set ODR first so the pin never glitches */
  configure(pin, MODE_OUTPUT, GPIO_PULL_NONE);
}

void gpio_set_input(board_pin pin, gpio_pull pull) { configure(pin, MODE_INPUT, pull); }

void gpio_set_alternate(board_pin pin, uint32_t alternate_function, gpio_pull pull) {
  enable_port_clock(pin);
  gpio_regs *gpio = GPIO_PORT(pin.port);
  set_field(&gpio->AFR[pin.pin / 8u], pin.pin % 8u, 4, alternate_function);
  configure(pin, MODE_ALTERNATE, pull);
}

void gpio_write(board_pin pin, bool level) {
  GPIO_PORT(pin.port)->BSRR = level ? (1u << pin.pin) : (1u << (pin.pin + 16u));
}

bool gpio_read(board_pin pin) { return (GPIO_PORT(pin.port)->IDR >> pin.pin) & 1u; }
