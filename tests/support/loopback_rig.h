// The stand-in rig of goniocal_loopback_peer: the protocol endpoint (MCU role, same library as
// the firmware) and a trivial table model that answers every command, with damage to the bytes on
// the line from the emulator's own injector (firmware/port/sim/link_faults.h). Used only by
// loopback_peer.cpp.
#pragma once

#include <poll.h>
#include <unistd.h>

#include <cerrno>
#include <cstdint>
#include <cstring>
#include <random>
#include <vector>

#include "goniocal/protocol/link.h"
#include "goniocal/protocol/messages.h"
#include "link_faults.h"

namespace goniocal::loopback {

// How the stand-in rig behaves (and misbehaves).
struct RigBehaviour {
  double drop = 0, corrupt = 0;  // per byte, both directions
  uint64_t seed = 1;
  int protocol_major = GP_PROTOCOL_VERSION_MAJOR;  // announced in IDENTIFY
  int protocol_minor = GP_PROTOCOL_VERSION_MINOR;  // announced, and its payloads sent (older: shorter)
  long message_table_hash = -1;                    // announced in IDENTIFY; -1: this build's
  int header_version = GP_PROTOCOL_VERSION_MAJOR;  // stamped on every frame sent
  bool garbage = false, silent = false;
  long move_ms = 20;  // homing and moves complete after this long
};

struct Motion {
  bool active = false;
  uint32_t done_at = 0;
  uint8_t axes = 0;
  bool trigger = false;
  bool homing = false;
};

class LoopbackRig {
 public:
  explicit LoopbackRig(const RigBehaviour& o) : options_(o), rng_(o.seed), faults_(o.seed) {
    faults_.drop = o.drop;
    faults_.corrupt = o.corrupt;
    gp_link_config config{};
    config.tx = [](void* user, const uint8_t* b, size_t n) { static_cast<LoopbackRig*>(user)->transmit(b, n); };
    config.deliver = [](void* user, uint8_t type, uint8_t seq, const uint8_t* p, size_t n) {
      static_cast<LoopbackRig*>(user)->execute(type, seq, p, n);
    };
    config.user = this;
    config.tx_slots = slots_;
    config.tx_slot_count = 8;
    config.retransmit_timeout_ms = GP_LINK_DEFAULT_RETRANSMIT_MS;
    config.max_retransmits = 0;
    config.hold_when_window_full = 1;
    gp_link_init(&link_, &config);
    status_.fault_axis = GP_NO_AXIS;
  }

  void set_fd(int fd) { fd_ = fd; }
  void receive(uint8_t* bytes, size_t n, uint32_t now) {
    now_ = now;
    if (options_.silent) return;
    if (options_.garbage) {
      std::vector<uint8_t> noise(n + 16);
      for (auto& b : noise) b = static_cast<uint8_t>(rng_());
      write_all(noise.data(), noise.size());
      return;
    }
    size_t kept = damage(bytes, n);
    gp_link_receive(&link_, bytes, kept, now);
  }
  void poll(uint32_t now) {
    now_ = now;
    status_.uptime_ticks = static_cast<uint64_t>(now) * 1000u;
    if (motion_.active && static_cast<int32_t>(now - motion_.done_at) >= 0) finish_motion();
    gp_link_poll(&link_, now);
  }

 private:
  // Drops and corrupts bytes in place; returns the new length.
  size_t damage(uint8_t* bytes, size_t n) {
    size_t w = 0;
    for (size_t i = 0; i < n; ++i) {
      uint8_t b = bytes[i];
      if (faults_.mangle(b)) bytes[w++] = b;
    }
    return w;
  }

  void write_all(const uint8_t* b, size_t n) {
    size_t done = 0;
    while (done < n && fd_ >= 0) {
      ssize_t k = ::write(fd_, b + done, n - done);
      if (k > 0) {
        done += static_cast<size_t>(k);
      } else if (k < 0 && errno == EAGAIN) {
        pollfd p{fd_, POLLOUT, 0};
        ::poll(&p, 1, 100);
      } else {
        return;
      }
    }
  }

  void transmit(const uint8_t* bytes, size_t n) {
    std::vector<uint8_t> out(bytes, bytes + n);
    if (options_.header_version != GP_PROTOCOL_VERSION_MAJOR) restamp_version(out);
    out.resize(damage(out.data(), out.size()));
    write_all(out.data(), out.size());
  }

  // Rewrites the header version of one encoded frame (for --header-version).
  void restamp_version(std::vector<uint8_t>& frame) {
    uint8_t raw[GP_MAX_RAW_FRAME];
    size_t len = gp_cobs_decode(frame.data() + 1, frame.size() - 2, raw, sizeof raw);
    gp_frame parsed;
    if (len == 0 || gp_frame_parse(raw, len, &parsed) != GP_FRAME_OK) return;
    parsed.header.version = static_cast<uint8_t>(options_.header_version);
    std::vector<uint8_t> again(GP_MAX_ENCODED_FRAME);
    again.resize(gp_frame_encode(&parsed.header, parsed.payload, parsed.payload_len, again.data(), again.size()));
    frame = again;
  }

  void reply(uint8_t type, uint8_t seq, uint8_t status, uint8_t bad_field = 0,
             const gp_layout* layout = nullptr, const void* body = nullptr) {
    gp_response_header h{seq, status, bad_field};
    uint8_t payload[GP_MAX_PAYLOAD];
    size_t n = gp_encode_response(&h, layout, body, payload, sizeof payload);
    // An older minor version's payload ends before the fields appended since.
    if (status == GP_STATUS_OK && layout != nullptr) {
      n = gp_layout_wire_size(&gp_response_header_layout) +
          gp_layout_wire_size_for_minor(layout, static_cast<uint8_t>(options_.protocol_minor));
    }
    gp_link_send(&link_, static_cast<uint8_t>(type | GP_RESPONSE_BIT), payload, n, now_, nullptr);
  }

  void event(uint8_t type, const gp_layout* layout, const void* body) {
    uint8_t payload[GP_MAX_PAYLOAD];
    size_t n = gp_encode(layout, body, payload, sizeof payload);
    gp_link_send(&link_, type, payload, n, now_, nullptr);  // a full window drops the event
  }

  bool in_limits(int32_t target, unsigned axis) const {
    return target >= soft_min_[axis] && target <= soft_max_[axis];
  }

  void execute(uint8_t type, uint8_t seq, const uint8_t* p, size_t n) {
    const gp_message_desc* desc = gp_find_message(type);
    if (desc == nullptr || desc->kind != GP_KIND_COMMAND) return reply(type, seq, GP_STATUS_UNKNOWN_MESSAGE);
    alignas(8) uint8_t request[128];
    if (gp_decode(desc->request, p, n, request) != GP_STATUS_OK) return reply(type, seq, GP_STATUS_BAD_LENGTH);
    switch (type) {
      case GP_MSG_IDENTIFY: return identify(seq);
      case GP_MSG_GET_STATUS:
        copy_counters();
        return reply(type, seq, GP_STATUS_OK, 0, &gp_status_reply_layout, &status_);
      case GP_MSG_CONFIG_GET:
      case GP_MSG_CONFIG_SET: return config(type, seq, request);
      case GP_MSG_HOME: {
        auto* r = reinterpret_cast<gp_home_request*>(request);
        if (r->axis_mask == 0 || (r->axis_mask & ~GP_AXIS_MASK_ALL) != 0) return reply(type, seq, GP_STATUS_BAD_VALUE, 1);
        if (motion_.active) return reply(type, seq, GP_STATUS_BUSY);
        reply(type, seq, GP_STATUS_OK);
        return start_motion(r->axis_mask, false, true);
      }
      case GP_MSG_MOVE: return move(seq, *reinterpret_cast<gp_move_request*>(request));
      case GP_MSG_STOP:
        reply(type, seq, GP_STATUS_OK);
        if (motion_.active) motion_.done_at = now_;
        return;
      case GP_MSG_TRIGGER: {
        reply(type, seq, GP_STATUS_OK);
        return fire_trigger(0);
      }
      case GP_MSG_CLEAR_FAULT:
        status_.state = GP_STATE_UNHOMED;
        status_.fault_cause = GP_FAULT_NONE;
        return reply(type, seq, GP_STATUS_OK);
      case GP_MSG_HEARTBEAT: return reply(type, seq, GP_STATUS_OK, 0, &gp_heartbeat_layout, request);
      case GP_MSG_ENTER_BOOTLOADER: return reply(type, seq, GP_STATUS_NOT_SUPPORTED);
      default: return reply(type, seq, GP_STATUS_UNKNOWN_MESSAGE);
    }
  }

  void identify(uint8_t seq) {
    gp_identify_reply id{};
    id.protocol_major = static_cast<uint8_t>(options_.protocol_major);
    id.protocol_minor = static_cast<uint8_t>(options_.protocol_minor);
    id.axis_count = GP_AXIS_COUNT;
    id.capabilities = GP_CAP_HARDWARE_TRIGGER | GP_CAP_INDEX_HOMING | GP_CAP_EMULATED;
    id.message_table_hash = options_.message_table_hash < 0 ? gp_message_table_hash()
                                                            : static_cast<uint32_t>(options_.message_table_hash);
    id.tick_hz = 1000000;
    std::strncpy(id.firmware_version, "loopback-1", sizeof id.firmware_version);
    std::strncpy(id.build_id, "loopback", sizeof id.build_id);
    for (unsigned i = 0; i < GP_MCU_ID_SIZE; ++i) id.mcu_id[i] = static_cast<uint8_t>(0xA0 + i);
    std::strncpy(id.board_name, "loopback-peer", sizeof id.board_name);
    for (unsigned a = 0; a < GP_AXIS_COUNT; ++a) {
      id.counts_per_rev[a] = counts_per_rev_;
      id.soft_limit_min[a] = soft_min_[a];
      id.soft_limit_max[a] = soft_max_[a];
    }
    id.link_window = link_.config.tx_slot_count;
    reply(GP_MSG_IDENTIFY, seq, GP_STATUS_OK, 0, &gp_identify_reply_layout, &id);
  }

  void config(uint8_t type, uint8_t seq, const uint8_t* request) {
    gp_config_reply r{};
    if (type == GP_MSG_CONFIG_SET) {
      auto* set = reinterpret_cast<const gp_config_set_request*>(request);
      if (set->param != GP_PARAM_SETTLE_WINDOW_COUNTS && set->param != GP_PARAM_SETTLE_TIME_MS) {
        return reply(type, seq, GP_STATUS_BAD_VALUE, 1);
      }
      if (set->value < 0) return reply(type, seq, GP_STATUS_BAD_VALUE, 2);
      params_[set->param] = set->value;
      r = {set->param, set->value};
    } else {
      auto* get = reinterpret_cast<const gp_config_get_request*>(request);
      if (get->param != GP_PARAM_SETTLE_WINDOW_COUNTS && get->param != GP_PARAM_SETTLE_TIME_MS) {
        return reply(type, seq, GP_STATUS_BAD_VALUE, 1);
      }
      r = {get->param, params_[get->param]};
    }
    reply(type, seq, GP_STATUS_OK, 0, &gp_config_reply_layout, &r);
  }

  void move(uint8_t seq, const gp_move_request& m) {
    if (m.axis_mask == 0 || (m.axis_mask & ~GP_AXIS_MASK_ALL) != 0) return reply(GP_MSG_MOVE, seq, GP_STATUS_BAD_VALUE, 1);
    if (m.mode > GP_MOVE_RELATIVE) return reply(GP_MSG_MOVE, seq, GP_STATUS_BAD_VALUE, 2);
    if (motion_.active) return reply(GP_MSG_MOVE, seq, GP_STATUS_BUSY);
    int32_t target[GP_AXIS_COUNT];
    for (unsigned a = 0; a < GP_AXIS_COUNT; ++a) {
      target[a] = status_.commanded[a];
      if ((m.axis_mask & (1u << a)) == 0) continue;
      if ((status_.axis_flags[a] & GP_AXIS_HOMED) == 0) return reply(GP_MSG_MOVE, seq, GP_STATUS_NOT_HOMED);
      target[a] = m.mode == GP_MOVE_RELATIVE ? status_.commanded[a] + m.target[a] : m.target[a];
      if (!in_limits(target[a], a)) return reply(GP_MSG_MOVE, seq, GP_STATUS_OUT_OF_LIMITS, 4);
    }
    for (unsigned a = 0; a < GP_AXIS_COUNT; ++a) status_.commanded[a] = target[a];
    reply(GP_MSG_MOVE, seq, GP_STATUS_OK);
    start_motion(m.axis_mask, (m.flags & GP_MOVE_TRIGGER_WHEN_SETTLED) != 0, false);
  }

  void start_motion(uint8_t axes, bool trigger, bool homing) {
    motion_ = {true, now_ + static_cast<uint32_t>(options_.move_ms), axes, trigger, homing};
    status_.state = homing ? GP_STATE_HOMING : GP_STATE_MOVING;
    for (unsigned a = 0; a < GP_AXIS_COUNT; ++a) {
      if (axes & (1u << a)) status_.axis_flags[a] = static_cast<uint8_t>((status_.axis_flags[a] & GP_AXIS_HOMED) | GP_AXIS_MOVING);
    }
  }

  void finish_motion() {
    motion_.active = false;
    for (unsigned a = 0; a < GP_AXIS_COUNT; ++a) {
      if ((motion_.axes & (1u << a)) == 0) continue;
      if (motion_.homing) status_.commanded[a] = 0;
      status_.encoder[a] = status_.commanded[a];
      status_.axis_flags[a] = static_cast<uint8_t>(GP_AXIS_HOMED | GP_AXIS_SETTLED);
      if (motion_.homing) {
        gp_homed_event h{static_cast<uint8_t>(a), 0};
        event(GP_MSG_EVENT_HOMED, &gp_homed_event_layout, &h);
      }
    }
    status_.state = GP_STATE_READY;
    for (unsigned a = 0; a < GP_AXIS_COUNT; ++a) {
      if ((status_.axis_flags[a] & GP_AXIS_HOMED) == 0) status_.state = GP_STATE_UNHOMED;
    }
    if (motion_.homing) return;
    const uint32_t settle_ticks = static_cast<uint32_t>(options_.move_ms) * 1000u;
    gp_settled_event s{{status_.encoder[0], status_.encoder[1]}, settle_ticks};
    event(GP_MSG_EVENT_SETTLED, &gp_settled_event_layout, &s);
    if (motion_.trigger) fire_trigger(settle_ticks);
  }

  void fire_trigger(uint32_t settle_ticks) {
    ++status_.trigger_count;
    gp_triggered_event t{status_.trigger_count, {status_.encoder[0], status_.encoder[1]}, settle_ticks,
                         static_cast<uint64_t>(now_) * 1000u};
    event(GP_MSG_EVENT_TRIGGERED, &gp_triggered_event_layout, &t);
  }

  void copy_counters() {
    const gp_link_counters* c = gp_link_get_counters(&link_);
    status_.crc_errors = c->crc_errors;
    status_.framing_errors = c->framing_errors;
    status_.retransmits = c->retransmits;
    status_.duplicates = c->duplicates;
    status_.out_of_order = c->out_of_order;
  }

  RigBehaviour options_;
  std::mt19937 rng_;  // --garbage's noise
  goniocal::sim::LinkFaults faults_;
  gp_link link_{};
  gp_tx_slot slots_[8]{};
  int fd_ = -1;
  uint32_t now_ = 0;
  gp_status_reply status_{};
  Motion motion_;
  int32_t params_[3] = {0, 50, 100};
  const uint32_t counts_per_rev_ = 1u << 20;
  const int32_t soft_min_[GP_AXIS_COUNT] = {-(1 << 19), -(1 << 17)};
  const int32_t soft_max_[GP_AXIS_COUNT] = {1 << 19, 1 << 17};
};

}  // namespace goniocal::loopback
