/* The firmware instance: one rig_core, the protocol link endpoint and the serial rings. */
#ifndef GONIOCAL_FW_FIRMWARE_INTERNAL_H
#define GONIOCAL_FW_FIRMWARE_INTERNAL_H

#include "goniocal/protocol/link.h"
#include "goniocal/protocol/messages.h"
#include "rig/core.h"
#include "rig/firmware.h"

#define RIG_RX_RING 512u  /* power of two */
#define RIG_TX_RING 2048u /* power of two: a full window of retransmissions fits */
#define RIG_LINK_WINDOW 8u

typedef struct rig_firmware {
  rig_core core;
  gp_link link;
  gp_tx_slot tx_slots[RIG_LINK_WINDOW];
  /* host -> MCU bytes: written by rig_isr_serial_rx, read by poll (single producer/consumer) */
  uint8_t rx_ring[RIG_RX_RING];
  volatile uint32_t rx_head, rx_tail;
  volatile uint32_t rx_overruns;
  /* MCU -> host bytes the port has not accepted yet */
  uint8_t tx_ring[RIG_TX_RING];
  uint32_t tx_head, tx_tail;
  uint32_t tx_overruns;
  uint8_t bootloader_pending;
  uint64_t bootloader_at;
} rig_firmware;

/* dispatch.c */
void rig_dispatch_deliver(void* user, uint8_t type, uint8_t seq, const uint8_t* payload,
                          size_t len);
/* Sends pending core events while the window has room for a response too. */
void rig_dispatch_events(rig_firmware* fw);
uint32_t rig_firmware_now_ms(const rig_firmware* fw);

#endif
