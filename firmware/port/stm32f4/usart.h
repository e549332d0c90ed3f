/* USART1, the host link: each received byte is handed to a callback from the RXNE interrupt
 * (the firmware core buffers it); transmission is interrupt-driven from a ring buffer. */
#ifndef GONIOCAL_USART_H
#define GONIOCAL_USART_H

#include <stddef.h>
#include <stdint.h>

typedef struct {
  uint32_t rx_line_errors; /* bytes dropped for framing, noise, parity or hardware overrun */
} usart_counters;

typedef void (*usart_rx_handler)(uint8_t byte);

/* on_rx runs in interrupt context for every byte received without a line error. */
void usart_init(uint32_t baud, usart_rx_handler on_rx);
/* Queues up to len bytes for transmission; returns how many fitted. Never blocks. */
size_t usart_write(const uint8_t *data, size_t len);
/* Free space in the transmit ring, so a caller can queue a whole frame or nothing. */
size_t usart_write_space(void);
/* Main-loop helper: moves queued bytes into the data register while it is empty. On the chip the
 * TXE interrupt does this by itself; QEMU's netduinoplus2 raises no TXE interrupt (its TXE is
 * always set), so there this call is what drains the ring. Same code on both. */
void usart_service(void);
usart_counters usart_get_counters(void);

#endif
