/* The one firmware instance a port runs: serial rings, the link endpoint, the core. */
#include <string.h>

#include "firmware_internal.h"

static rig_firmware the_firmware;

uint32_t rig_firmware_now_ms(const rig_firmware* fw) {
  return (uint32_t)(fw->core.now / fw->core.ticks_per_ms);
}

/* The link wants every byte taken: keep what the port cannot accept yet in the TX ring. On
 * overflow the bytes are dropped and counted; the link's retransmission recovers. */
static void link_tx(void* user, const uint8_t* bytes, size_t len) {
  rig_firmware* fw = user;
  for (size_t i = 0; i < len; ++i) {
    if (fw->tx_head - fw->tx_tail == RIG_TX_RING) {
      fw->tx_overruns += (uint32_t)(len - i);
      return;
    }
    fw->tx_ring[fw->tx_head++ % RIG_TX_RING] = bytes[i];
  }
}

static void drain_tx(rig_firmware* fw) {
  const rig_port* port = fw->core.port;
  while (fw->tx_head != fw->tx_tail) {
    const uint32_t start = fw->tx_tail % RIG_TX_RING;
    uint32_t chunk = fw->tx_head - fw->tx_tail;
    if (chunk > RIG_TX_RING - start) chunk = RIG_TX_RING - start;
    const size_t sent = port->serial_write(port->ctx, &fw->tx_ring[start], chunk);
    fw->tx_tail += (uint32_t)sent;
    if (sent < chunk) return;
  }
}

static void drain_rx(rig_firmware* fw) {
  uint8_t chunk[64];
  while (fw->rx_tail != fw->rx_head) {
    size_t n = 0;
    while (n < sizeof chunk && fw->rx_tail != fw->rx_head) {
      chunk[n++] = fw->rx_ring[fw->rx_tail % RIG_RX_RING];
      fw->rx_tail = fw->rx_tail + 1;
    }
    gp_link_receive(&fw->link, chunk, n, rig_firmware_now_ms(fw));
  }
}

void rig_firmware_init(const rig_port* port) {
  rig_firmware* fw = &the_firmware;
  memset(fw, 0, sizeof *fw);
  rig_core_init(&fw->core, port);
  gp_link_config config;
  memset(&config, 0, sizeof config);
  config.tx = link_tx;
  config.deliver = rig_dispatch_deliver;
  config.user = fw;
  config.tx_slots = fw->tx_slots;
  config.tx_slot_count = RIG_LINK_WINDOW;
  config.max_retransmits = 0;        /* the MCU never gives up; a new host resets the session */
  config.hold_when_window_full = 1;  /* every accepted command can be answered at once */
  gp_link_init(&fw->link, &config);
}

void rig_firmware_poll(void) {
  rig_firmware* fw = &the_firmware;
  const rig_port* port = fw->core.port;
  rig_core_poll(&fw->core, port->ticks_now(port->ctx));
  drain_rx(fw);
  gp_link_poll(&fw->link, rig_firmware_now_ms(fw));
  rig_dispatch_events(fw);
  drain_tx(fw);
  port->watchdog_kick(port->ctx);
  /* LED: slow blink when healthy, fast when the alarm is latched. */
  const uint64_t period_ms = fw->core.fault != RIG_FAULT_NONE ? 100u : 500u;
  port->status_led(port->ctx, (rig_firmware_now_ms(fw) / period_ms) % 2u == 0u);
  if (fw->bootloader_pending && port->enter_bootloader != NULL &&
      ((gp_link_in_flight(&fw->link) == 0 && fw->tx_head == fw->tx_tail) ||
       fw->core.now > fw->bootloader_at)) {
    port->enter_bootloader(port->ctx);
  }
}

void rig_isr_step_tick(void) { rig_core_step_tick(&the_firmware.core); }

void rig_isr_encoder_index(uint8_t axis, int32_t count_at_index) {
  rig_core_index(&the_firmware.core, axis, count_at_index);
}

void rig_isr_trigger_edge(uint32_t tick, int32_t count_psi, int32_t count_phi) {
  rig_core_trigger_edge(&the_firmware.core, tick, count_psi, count_phi);
}

void rig_isr_exposure_edge(uint32_t tick, bool active) {
  rig_core_exposure_edge(&the_firmware.core, tick, active);
}

void rig_isr_serial_rx(uint8_t byte) {
  rig_firmware* fw = &the_firmware;
  if (fw->rx_head - fw->rx_tail == RIG_RX_RING) {
    fw->rx_overruns = fw->rx_overruns + 1;
    return;
  }
  fw->rx_ring[fw->rx_head % RIG_RX_RING] = byte;
  fw->rx_head = fw->rx_head + 1; /* publish after the byte is stored */
}

void rig_isr_safety_input(void) { rig_core_safety_input(&the_firmware.core); }

bool rig_firmware_busy(void) { return rig_core_busy(&the_firmware.core); }
