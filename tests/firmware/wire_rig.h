// The whole firmware (core, dispatcher, link endpoint) on the simulated board, spoken to through
// a second protocol endpoint as a host would: frames, seq/ack and all. For the tests that pin
// what SPEC.md says about each command. The firmware instance is wired like firmware.c's
// rig_firmware_poll (core poll, link receive, link poll, events), minus the serial rings.
#pragma once

#include <cstdint>
#include <cstring>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

extern "C" {
#include "board.h"
#include "firmware_internal.h"
#include "goniocal/protocol/link.h"
#include "goniocal/protocol/messages.h"
}

namespace goniocal::firmware_test {

struct WireReply {
  uint8_t type = 0;
  uint8_t status = 0xff;
  uint8_t bad_field = 0;
  std::vector<uint8_t> body;
};

struct WireEvent {
  uint8_t type = 0;
  std::vector<uint8_t> payload;
};

class WireRig {
 public:
  // The default table with its index near where it stands at power-up: homing is short.
  WireRig() {
    sim_axis_params params[RIG_AXIS_COUNT];
    for (int axis = 0; axis < static_cast<int>(RIG_AXIS_COUNT); ++axis) {
      sim_axis_params_default(&params[axis], axis);
      params[axis].index_deg = params[axis].start_deg + 0.05;
    }
    sim_board_init(&board, params);
    sim_board_attach_core(&board, &fw.core);
    rig_core_init(&fw.core, &board.port);
    gp_link_config config{};
    config.tx = [](void* u, const uint8_t* b, size_t n) {
      auto* self = static_cast<WireRig*>(u);
      self->to_host.insert(self->to_host.end(), b, b + n);
    };
    config.deliver = [](void* u, uint8_t type, uint8_t seq, const uint8_t* p, size_t n) {
      rig_dispatch_deliver(&static_cast<WireRig*>(u)->fw, type, seq, p, n);
    };
    config.user = this;
    config.tx_slots = fw.tx_slots;
    config.tx_slot_count = RIG_LINK_WINDOW;
    config.hold_when_window_full = 1;
    gp_link_init(&fw.link, &config);

    gp_link_config h{};
    h.tx = [](void* u, const uint8_t* b, size_t n) {
      auto* self = static_cast<WireRig*>(u);
      self->to_mcu.insert(self->to_mcu.end(), b, b + n);
    };
    h.deliver = [](void* u, uint8_t type, uint8_t, const uint8_t* p, size_t n) {
      static_cast<WireRig*>(u)->host_deliver(type, p, n);
    };
    h.user = this;
    h.tx_slots = host_slots;
    h.tx_slot_count = 8;
    gp_link_init(&host, &h);
    gp_link_connect(&host, 0x5eedf00du, now_ms());
    for (int i = 0; i < 100 && gp_link_get_state(&host) != GP_LINK_UP; ++i) run_ms(1);
    if (gp_link_get_state(&host) != GP_LINK_UP) throw std::runtime_error("WireRig: no session");
  }
  WireRig(const WireRig&) = delete;
  WireRig& operator=(const WireRig&) = delete;

  // Sends a reliable frame of any type; returns its seq (nullopt if the host window is full).
  std::optional<uint8_t> send(uint8_t type, const std::vector<uint8_t>& payload = {}) {
    uint8_t seq = 0;
    if (gp_link_send(&host, type, payload.data(), payload.size(), now_ms(), &seq) != GP_SEND_OK) return std::nullopt;
    pump();
    return seq;
  }
  // Sends a command and runs the clock until its reply; throws if none comes within 1 s.
  WireReply request(uint8_t type, const std::vector<uint8_t>& payload = {}) {
    const auto seq = send(type, payload);
    if (!seq) throw std::runtime_error("WireRig: host window full");
    for (int i = 0; i < 1000; ++i) {
      for (auto it = replies.begin(); it != replies.end(); ++it) {
        if (it->first == *seq) {
          WireReply r = it->second;
          replies.erase(it);
          return r;
        }
      }
      run_ms(1);
    }
    throw std::runtime_error(std::string("WireRig: no reply to ") + gp_message_name(type));
  }
  template <typename T>
  static std::vector<uint8_t> encode(const gp_layout& layout, const T& value) {
    std::vector<uint8_t> out(GP_MAX_PAYLOAD);
    out.resize(gp_encode(&layout, &value, out.data(), out.size()));
    return out;
  }
  template <typename T>
  static T decode(const gp_layout& layout, const std::vector<uint8_t>& bytes) {
    T value{};
    if (gp_decode(&layout, bytes.data(), bytes.size(), &value) != GP_STATUS_OK) {
      throw std::runtime_error(std::string("WireRig: short ") + layout.name);
    }
    return value;
  }

  // Typed helpers (status ok expected unless noted).
  WireReply config_set(uint16_t param, int32_t value) {
    return request(GP_MSG_CONFIG_SET, encode(gp_config_set_request_layout, gp_config_set_request{param, value}));
  }
  WireReply config_get(uint16_t param) {
    return request(GP_MSG_CONFIG_GET, encode(gp_config_get_request_layout, gp_config_get_request{param}));
  }
  int32_t config_value(uint16_t param) {
    const WireReply r = config_get(param);
    if (r.status != GP_STATUS_OK) throw std::runtime_error("WireRig: CONFIG_GET refused");
    return decode<gp_config_reply>(gp_config_reply_layout, r.body).value;
  }
  WireReply move(uint8_t mask, int32_t psi, int32_t phi, bool relative = false, uint8_t flags = 0) {
    gp_move_request m{};
    m.axis_mask = mask;
    m.mode = relative ? GP_MOVE_RELATIVE : GP_MOVE_ABSOLUTE;
    m.flags = flags;
    m.target[0] = psi;
    m.target[1] = phi;
    return request(GP_MSG_MOVE, encode(gp_move_request_layout, m));
  }
  WireReply home(uint8_t mask) { return request(GP_MSG_HOME, encode(gp_home_request_layout, gp_home_request{mask})); }
  gp_status_reply status() {
    const WireReply r = request(GP_MSG_GET_STATUS);
    return decode<gp_status_reply>(gp_status_reply_layout, r.body);
  }
  // Runs until an event of `type` arrived (returned and removed) or `max_ms` passed.
  std::optional<WireEvent> wait_event(uint8_t type, double max_ms = 20000) {
    for (double t = 0;; t += 1) {
      for (auto it = events.begin(); it != events.end(); ++it) {
        if (it->type == type) {
          WireEvent e = *it;
          events.erase(it);
          return e;
        }
      }
      if (t >= max_ms) return std::nullopt;
      run_ms(1);
    }
  }
  bool home_both() {
    if (home(0x3).status != GP_STATUS_OK) return false;
    return wait_event(GP_MSG_EVENT_HOMED) && wait_event(GP_MSG_EVENT_HOMED);
  }
  // Runs until nothing is in progress (GET_STATUS state not homing/moving/settling).
  bool run_until_idle(double max_ms = 20000) {
    for (double t = 0; t < max_ms; t += 5) {
      run_ms(5);
      if (!rig_core_busy(&fw.core)) return true;
    }
    return false;
  }

  void run_ms(double ms) { sim_board_run(&board, static_cast<uint64_t>(ms * 1000.0), &WireRig::poll, this, 200); }
  uint8_t host_in_flight() const { return gp_link_in_flight(&host); }

  sim_board board{};
  rig_firmware fw{};
  gp_link host{};
  gp_tx_slot host_slots[8]{};
  std::vector<std::pair<uint8_t, WireReply>> replies;  // by request_seq
  std::vector<WireEvent> events;
  std::vector<uint8_t> unexpected_types;  // frames from the MCU that are neither a reply nor an event

 private:
  uint32_t now_ms() const { return static_cast<uint32_t>(board.now / 1000u); }

  void host_deliver(uint8_t type, const uint8_t* p, size_t n) {
    const gp_message_desc* desc = gp_find_message(type);
    if ((type & GP_RESPONSE_BIT) != 0) {
      gp_response_header header{};
      if (gp_decode(&gp_response_header_layout, p, n, &header) != GP_STATUS_OK) throw std::runtime_error("short reply");
      WireReply r;
      r.type = type;
      r.status = header.status;
      r.bad_field = header.bad_field;
      r.body.assign(p + 3, p + n);
      replies.emplace_back(header.request_seq, r);
    } else if (desc != nullptr && desc->kind == GP_KIND_EVENT) {
      events.push_back({type, std::vector<uint8_t>(p, p + n)});
    } else {
      unexpected_types.push_back(type);
    }
  }

  void pump() {
    while (!to_mcu.empty() || !to_host.empty()) {
      if (!to_mcu.empty()) {
        std::vector<uint8_t> chunk;
        chunk.swap(to_mcu);
        gp_link_receive(&fw.link, chunk.data(), chunk.size(), rig_firmware_now_ms(&fw));
      }
      if (!to_host.empty()) {
        std::vector<uint8_t> chunk;
        chunk.swap(to_host);
        gp_link_receive(&host, chunk.data(), chunk.size(), now_ms());
      }
    }
  }

  static void poll(void* user) {
    auto* self = static_cast<WireRig*>(user);
    rig_core_poll(&self->fw.core, self->board.port.ticks_now(self->board.port.ctx));
    self->pump();
    gp_link_poll(&self->fw.link, rig_firmware_now_ms(&self->fw));
    rig_dispatch_events(&self->fw);
    gp_link_poll(&self->host, self->now_ms());
    self->pump();
  }

  std::vector<uint8_t> to_mcu, to_host;
};

}  // namespace goniocal::firmware_test
