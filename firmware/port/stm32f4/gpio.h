/* GPIO pin set-up and access. */
#ifndef GONIOCAL_GPIO_H
#define GONIOCAL_GPIO_H

#include <stdbool.h>
#include <stdint.h>

#include "board.h"

typedef enum { GPIO_PULL_NONE = 0, GPIO_PULL_UP = 1, GPIO_PULL_DOWN = 2 } gpio_pull;

void gpio_set_output(board_pin pin, bool initial_level);
void gpio_set_input(board_pin pin, gpio_pull pull);
void gpio_set_alternate(board_pin pin, uint32_t alternate_function, gpio_pull pull);
void gpio_write(board_pin pin, bool level);
bool gpio_read(board_pin pin);

#endif
