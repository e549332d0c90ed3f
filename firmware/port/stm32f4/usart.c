/* USART1 driver (RM0090 section 30). Receive: the RXNE interrupt passes each byte on. Transmit:
 * a single-producer (main loop), single-consumer (TXE interrupt) ring, so neither ever waits. */
#include "usart.h"

#include "board.h"
#include "clock.h"
#include "gpio.h"
#include "irq_priority.h"
#include "stm32f405_regs.h"

enum { TX_RING_SIZE = 1024 }; /* a power of two: several full frames */

typedef struct {
  volatile uint16_t head; /* written by the producer only */
  volatile uint16_t tail; /* written by the consumer only */
} ring_indices;

static uint8_t tx_ring[TX_RING_SIZE];
static ring_indices tx;
static usart_rx_handler rx_handler;
static volatile uint32_t rx_line_errors;

void usart_init(uint32_t baud, usart_rx_handler on_rx) {
  rx_handler = on_rx;
  RCC->APB2ENR |= RCC_APB2ENR_USART1EN;
  (void)RCC->APB2ENR;
  gpio_set_alternate(BOARD_USART1_TX, BOARD_USART1_AF, GPIO_PULL_NONE);
  gpio_set_alternate(BOARD_USART1_RX, BOARD_USART1_AF, GPIO_PULL_UP);

  /* 16x oversampling: BRR = f_pclk / baud, rounded (mantissa and fraction in one field). */
  const uint32_t pclk = clock_get()->apb2_hz;
  USART1->BRR = (pclk + baud / 2u) / baud;
  USART1->CR2 = 0; /* 1 stop bit */
  USART1->CR3 = 0; /* no flow control */
  USART1->CR1 = USART_CR1_UE | USART_CR1_TE | USART_CR1_RE | USART_CR1_RXNEIE; /* 8N1 */
  nvic_enable(IRQ_USART1, IRQ_PRIORITY_CORE_HOOKS);
}

size_t usart_write_space(void) {
  const uint16_t used = (uint16_t)((tx.head - tx.tail) & (TX_RING_SIZE - 1u));
  return (size_t)(TX_RING_SIZE - 1u - used);
}

size_t usart_write(const uint8_t *data, size_t len) {
  size_t count = 0;
  while (count < len) {
    uint16_t next = (uint16_t)((tx.head + 1u) & (TX_RING_SIZE - 1u));
    if (next == tx.tail) break;
    tx_ring[tx.head] = data[count++];
    tx.head = next;
  }
  if (count > 0) {
    uint32_t primask = irq_save(); /* the interrupt clears TXEIE in the same register */
    USART1->CR1 |= USART_CR1_TXEIE; /* the interrupt drains the ring */
    irq_restore(primask);
  }
  return count;
}

static void send_queued_while_empty(void) {
  while ((USART1->SR & USART_SR_TXE) && tx.tail != tx.head) {
    USART1->DR = tx_ring[tx.tail];
    tx.tail = (uint16_t)((tx.tail + 1u) & (TX_RING_SIZE - 1u));
  }
  if (tx.tail == tx.head) USART1->CR1 &= ~USART_CR1_TXEIE;
}

void usart_service(void) {
  uint32_t primask = irq_save(); /* the interrupt consumes the same ring */
  send_queued_while_empty();
  irq_restore(primask);
}

usart_counters usart_get_counters(void) { return (usart_counters){rx_line_errors}; }

void usart1_irq_handler(void);
void usart1_irq_handler(void) {
  const uint32_t status = USART1->SR;
  if (status & (USART_SR_RXNE | USART_SR_ERRORS)) {
    /* Reading DR after SR also clears the error flags. */
    const uint8_t byte = (uint8_t)USART1->DR;
    if (status & USART_SR_ERRORS) {
      rx_line_errors++; /* the protocol's CRC and retransmission recover the frame */
    } else if (rx_handler) {
      rx_handler(byte);
    }
  }
  if ((USART1->CR1 & USART_CR1_TXEIE) && (status & USART_SR_TXE)) send_queued_while_empty();
}
