// RigClient: see rig_client.h.
#include "rig/rig_client.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <limits>

#include "goniocal/protocol/params.h"

namespace goniocal::rig {
namespace {

std::string lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return s;
}

std::array<double, 2> to_deg(const RigClient& rig, const int32_t counts[2]) {
  return {rig.counts_to_deg(kPsi, counts[0]), rig.counts_to_deg(kPhi, counts[1])};
}

std::string hex(const uint8_t* bytes, size_t n) {
  std::string out;
  char two[3];
  for (size_t i = 0; i < n; ++i) {
    std::snprintf(two, sizeof two, "%02x", bytes[i]);
    out += two;
  }
  return out;
}

std::string seconds_text(std::chrono::milliseconds ms) {
  char text[32];
  std::snprintf(text, sizeof text, "%g s", static_cast<double>(ms.count()) / 1000.0);
  return text;
}

}  // namespace

std::string fault_name(uint8_t cause) { return gp_fault_name(cause); }

std::string axis_name(uint8_t axis) { return axis == kPsi ? "psi" : axis == kPhi ? "phi" : "none"; }

RigFault::RigFault(const FaultReport& report)
    : RigFault(report, [&] {
        char text[200];
        std::snprintf(text, sizeof text, "rig fault: %s (axis %s) at psi %.6f deg, phi %.6f deg", report.name.c_str(),
                      axis_name(report.axis).c_str(), report.deg[0], report.deg[1]);
        return std::string(text);
      }()) {}

RigFault::RigFault(const FaultReport& report, const std::string& message)
    : Error(ErrorKind::rig_fault, message), report_(report) {}

SettleTimeout::SettleTimeout(const FaultReport& report, bool cleared)
    : RigFault(report, "the table did not settle in time (" + report.name + ", axis " + axis_name(report.axis) +
                           (cleared ? "; fault cleared)" : ")")),
      cleared_(cleared) {}

FaultActive::FaultActive(const link::CommandRefused& refused, const FaultReport& latched)
    : link::CommandRefused(refused.command(), refused.status(), refused.bad_field(),
                           std::string(refused.what()) + " (" + latched.name + ", axis " + axis_name(latched.axis) +
                               "; clear it with goniocal rig clear-fault once its cause is gone)"),
      latched_(latched) {}

RigClient::RigClient(std::unique_ptr<link::RigLink> link, ClientOptions options)
    : link_(std::move(link)), options_(options), identity_(link_->identity()) {
  const gp_identify_reply& id = identity_;
  info_.protocol_version = std::to_string(id.protocol_major) + "." + std::to_string(id.protocol_minor);
  info_.firmware_version = link::text_field(id.firmware_version, sizeof id.firmware_version);
  info_.build_id = link::text_field(id.build_id, sizeof id.build_id);
  info_.board = link::text_field(id.board_name, sizeof id.board_name);
  info_.mcu_id = hex(id.mcu_id, GP_MCU_ID_SIZE);
  info_.capabilities = id.capabilities;
  info_.message_table_hash = id.message_table_hash;
  info_.message_table_matches = id.message_table_hash == gp_message_table_hash();
  info_.tick_hz = id.tick_hz;
  for (uint8_t a = 0; a < id.axis_count && a < GP_AXIS_COUNT; ++a) {
    info_.axes.push_back({id.counts_per_rev[a], id.soft_limit_min[a], id.soft_limit_max[a],
                          counts_to_deg(a, id.soft_limit_min[a]), counts_to_deg(a, id.soft_limit_max[a])});
  }
}

std::unique_ptr<RigClient> RigClient::open(const std::string& port, const link::LinkOptions& link,
                                           ClientOptions options) {
  return std::make_unique<RigClient>(link::RigLink::open(port, link), options);
}

const std::string& RigClient::port() const { return link_->port(); }

link::LinkHealth RigClient::health() const { return link_->health(); }

double RigClient::counts_to_deg(uint8_t axis, double counts) const {
  const uint32_t per_rev = identity_.counts_per_rev[axis];
  if (per_rev == 0) return std::numeric_limits<double>::quiet_NaN();
  return counts * 360.0 / per_rev;
}

int32_t RigClient::deg_to_counts(uint8_t axis, double deg) const {
  const uint32_t per_rev = identity_.counts_per_rev[axis];
  if (per_rev == 0) {
    throw Error(ErrorKind::incompatible, "the rig at " + port() + " reports 0 counts per revolution on axis " +
                                             axis_name(axis) + ": cannot move it in degrees");
  }
  const double counts = std::round(deg * static_cast<double>(per_rev) / 360.0);
  if (!(std::abs(counts) < 2147483647.0)) {
    throw Error(ErrorKind::bad_input, "angle " + std::to_string(deg) + " deg is out of range");
  }
  return static_cast<int32_t>(counts);
}

double RigClient::ticks_to_s(uint64_t ticks) const {
  return identity_.tick_hz ? static_cast<double>(ticks) / identity_.tick_hz : 0.0;
}

RigStatus RigClient::status() {
  RigStatus s;
  s.raw = link_->get_status();
  s.state = gp_state_name(s.raw.state);
  s.faulted = s.raw.state == GP_STATE_FAULT;
  s.fault = fault_name(s.raw.fault_cause);
  s.fault_cause = s.raw.fault_cause;
  s.fault_axis = s.raw.fault_axis;
  for (uint8_t a = 0; a < 2; ++a) {
    AxisStatus& axis = s.axes[a];
    axis.commanded_counts = s.raw.commanded[a];
    axis.encoder_counts = s.raw.encoder[a];
    if (identity_.protocol_minor >= 1) axis.target_counts = s.raw.target[a];
    axis.encoder_deg = counts_to_deg(a, s.raw.encoder[a]);
    axis.homed = (s.raw.axis_flags[a] & GP_AXIS_HOMED) != 0;
    axis.moving = (s.raw.axis_flags[a] & GP_AXIS_MOVING) != 0;
    axis.settled = (s.raw.axis_flags[a] & GP_AXIS_SETTLED) != 0;
  }
  s.uptime_s = ticks_to_s(s.raw.uptime_ticks);
  s.trigger_count = s.raw.trigger_count;
  s.mcu_link = {s.raw.crc_errors, s.raw.framing_errors, s.raw.retransmits, s.raw.duplicates, s.raw.out_of_order};
  last_trigger_count_ = std::max(last_trigger_count_, s.trigger_count);
  return s;
}

RigEvent RigClient::decode(const link::Event& event) const {
  RigEvent out;
  if (const auto* h = std::get_if<gp_homed_event>(&event.data)) {
    out.type = "homed";
    out.axis = h->axis;
  } else if (const auto* s = std::get_if<gp_settled_event>(&event.data)) {
    out.type = "settled";
    Settled settled;
    std::copy(std::begin(s->encoder), std::end(s->encoder), settled.counts.begin());
    settled.deg = to_deg(*this, s->encoder);
    settled.settle_time_s = ticks_to_s(s->settle_time_ticks);
    out.settled = settled;
  } else if (const auto* t = std::get_if<gp_triggered_event>(&event.data)) {
    out.type = "triggered";
    Triggered triggered;
    triggered.trigger_count = t->trigger_count;
    std::copy(std::begin(t->encoder), std::end(t->encoder), triggered.counts.begin());
    triggered.deg = to_deg(*this, t->encoder);
    triggered.settle_time_s = ticks_to_s(t->settle_time_ticks);
    triggered.timestamp_ticks = t->timestamp_ticks;
    triggered.timestamp_s = ticks_to_s(t->timestamp_ticks);
    out.triggered = triggered;
  } else if (const auto* f = std::get_if<gp_fault_event>(&event.data)) {
    out.type = "fault";
    out.axis = f->axis;
    FaultReport report;
    report.cause = f->cause;
    report.name = fault_name(f->cause);
    report.axis = f->axis;
    std::copy(std::begin(f->encoder), std::end(f->encoder), report.counts.begin());
    report.deg = to_deg(*this, f->encoder);
    out.fault = report;
  }
  return out;
}

link::Event RigClient::wait_for(uint8_t type, std::chrono::milliseconds timeout,
                                const std::function<bool(const link::Event&)>& also) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  const bool heartbeats = options_.heartbeat_interval.count() > 0;
  uint32_t token = 1;
  for (;;) {
    const auto left =
        std::chrono::duration_cast<std::chrono::milliseconds>(deadline - std::chrono::steady_clock::now());
    auto event = link_->wait_event(
        [&](const link::Event& e) {
          return e.type == GP_MSG_EVENT_FAULT || (e.type == type && (!also || also(e)));
        },
        std::max(std::chrono::milliseconds(0), heartbeats ? std::min(left, options_.heartbeat_interval) : left));
    if (event) {
      if (event->type != GP_MSG_EVENT_FAULT) return *event;
      const FaultReport fault = *decode(*event).fault;
      if (fault.cause == GP_FAULT_SETTLE_TIMEOUT) throw SettleTimeout(fault, false);
      throw RigFault(fault);
    }
    if (std::chrono::steady_clock::now() >= deadline) {
      throw RigTimeout(std::string("no ") + gp_message_name(type) + " event from the rig at " + port() + " within " +
                       seconds_text(timeout));
    }
    if (heartbeats) (void)link_->heartbeat(token++);  // keeps a HEARTBEAT_TIMEOUT watch satisfied
  }
}

Triggered RigClient::wait_triggered(std::chrono::milliseconds timeout) {
  const uint32_t after = last_trigger_count_;
  // Older TRIGGERED events belong to an attempt that was abandoned (or to another program).
  const link::Event event = wait_for(GP_MSG_EVENT_TRIGGERED, timeout, [after](const link::Event& e) {
    return std::get<gp_triggered_event>(e.data).trigger_count > after;
  });
  Triggered t = *decode(event).triggered;
  last_trigger_count_ = std::max(last_trigger_count_, t.trigger_count);
  return t;
}

FaultReport RigClient::latched_fault() {
  const RigStatus s = status();
  FaultReport report;
  report.cause = s.fault_cause;
  report.name = s.fault;
  report.axis = s.fault_axis;
  for (uint8_t a = 0; a < 2; ++a) {
    report.counts[a] = s.axes[a].encoder_counts;
    report.deg[a] = s.axes[a].encoder_deg;
  }
  return report;
}

template <typename Command>
auto RigClient::guarded(Command&& command) -> decltype(command()) {
  try {
    return command();
  } catch (const link::CommandRefused& e) {
    if (e.status() != GP_STATUS_FAULT_ACTIVE) throw;
    FaultReport latched;
    try {
      latched = latched_fault();
    } catch (const Error&) {
      throw e;  // the refusal stands on its own when the status cannot be read
    }
    throw FaultActive(e, latched);
  }
}

void RigClient::home(uint8_t axis_mask) {
  link_->clear_events();
  guarded([&] { link_->home(axis_mask); });
  const auto deadline = std::chrono::steady_clock::now() + options_.home_timeout;
  for (uint8_t axis = 0; axis < 2; ++axis) {
    if (!(axis_mask & (1u << axis))) continue;
    const auto left =
        std::chrono::duration_cast<std::chrono::milliseconds>(deadline - std::chrono::steady_clock::now());
    wait_for(GP_MSG_EVENT_HOMED, std::max(left, std::chrono::milliseconds(0)), [axis](const link::Event& e) {
      return std::get<gp_homed_event>(e.data).axis == axis;
    });
  }
}

MoveResult RigClient::move(const MoveRequest& request, bool wait) {
  gp_move_request m{};
  m.mode = request.relative ? GP_MOVE_RELATIVE : GP_MOVE_ABSOLUTE;
  m.flags = request.trigger_when_settled ? GP_MOVE_TRIGGER_WHEN_SETTLED : 0;
  for (uint8_t axis = 0; axis < 2; ++axis) {
    if (!request.target[axis]) continue;
    m.axis_mask = static_cast<uint8_t>(m.axis_mask | (1u << axis));
    const double v = *request.target[axis];
    if (request.in_counts) {
      if (!(std::abs(v) < 2147483647.0) || v != std::round(v)) {
        throw Error(ErrorKind::bad_input, axis_name(axis) + " target " + std::to_string(v) + " is not a count");
      }
      m.target[axis] = static_cast<int32_t>(v);
    } else {
      m.target[axis] = deg_to_counts(axis, v);
    }
  }
  if (m.axis_mask == 0) throw Error(ErrorKind::usage, "move: give a target for psi and/or phi");
  link_->clear_events();
  try {
    guarded([&] { link_->move(m); });
  } catch (const FaultActive&) {
    throw;
  } catch (const link::CommandRefused& e) {
    if (e.status() != GP_STATUS_OUT_OF_LIMITS) throw;
    // The reply names the field, not the axis: say which target lies outside which limits.
    std::string which;
    for (uint8_t axis = 0; axis < 2; ++axis) {
      if (!(m.axis_mask & (1u << axis))) continue;
      const int32_t lo = config_get("soft_limit_min", axis), hi = config_get("soft_limit_max", axis);
      if (m.mode == GP_MOVE_ABSOLUTE && m.target[axis] >= lo && m.target[axis] <= hi) continue;
      which += (which.empty() ? "" : "; ") + axis_name(axis) + " target " + std::to_string(m.target[axis]) +
               " counts" + (m.mode == GP_MOVE_RELATIVE ? " (relative)" : "") + ", soft limits " + std::to_string(lo) +
               " .. " + std::to_string(hi);
    }
    throw link::CommandRefused(e.command(), e.status(), e.bad_field(), std::string(e.what()) + ": " + which);
  }
  MoveResult result;
  if (!wait) return result;
  result.settled = decode(wait_for(GP_MSG_EVENT_SETTLED, options_.motion_timeout)).settled;
  if (request.trigger_when_settled) result.triggered = wait_triggered(options_.motion_timeout);
  return result;
}

Triggered RigClient::move_and_trigger(double psi_deg, double phi_deg) {
  MoveRequest request;
  request.target = {psi_deg, phi_deg};
  request.trigger_when_settled = true;
  move(request, false);
  try {
    return wait_triggered(options_.motion_timeout);
  } catch (const SettleTimeout& e) {
    clear_fault();  // nothing is wrong but the time: the next attempt may well settle
    throw SettleTimeout(e.report(), true);
  }
}

Triggered RigClient::trigger(std::chrono::milliseconds timeout) {
  link_->clear_events();
  guarded([&] { link_->trigger(); });
  return wait_triggered(timeout.count() > 0 ? timeout : options_.motion_timeout);
}

void RigClient::stop() { guarded([&] { link_->stop(); }); }
void RigClient::clear_fault() { link_->clear_fault(); }
uint32_t RigClient::heartbeat(uint32_t token) { return link_->heartbeat(token); }
void RigClient::enter_bootloader() { guarded([&] { link_->enter_bootloader(); }); }

// Names come from the protocol's parameter table (goniocal/protocol/params.h, SPEC.md 6.4).
std::vector<RigClient::ConfigName> RigClient::config_names() {
  std::vector<ConfigName> names;
  for (size_t i = 0; i < gp_param_count; ++i) {
    const gp_param& p = gp_params[i];
    const gp_config_field* f = gp_config_field_find(p.field);
    names.push_back({p.name, p.unit,
                     std::string(f->summary) + " (field " + f->name + (p.both_axes ? ", both axes" : "") + ")",
                     p.per_axis != 0});
  }
  for (size_t i = 0; i < gp_config_field_count; ++i) {
    const gp_config_field& f = gp_config_fields[i];
    names.push_back({f.name, f.unit,
                     "firmware field " + std::to_string(f.id) + ", " + std::to_string(f.min) + ".." +
                         std::to_string(f.max) + ", default " + std::to_string(f.default_value),
                     f.per_axis != 0});
  }
  return names;
}

uint16_t RigClient::param_id(const std::string& name, std::optional<uint8_t> axis) const {
  const std::string key = lower(name);
  auto check_axis = [&](bool per_axis) -> uint8_t {
    if (per_axis && !axis) throw Error(ErrorKind::usage, "config '" + name + "' is per axis: give --axis psi|phi");
    if (!per_axis && axis) throw Error(ErrorKind::usage, "config '" + name + "' is not per axis: drop --axis");
    if (axis && *axis > 1) throw Error(ErrorKind::usage, "axis must be psi (0) or phi (1)");
    return axis.value_or(0);
  };
  for (size_t i = 0; i < gp_param_count; ++i) {
    const gp_param& p = gp_params[i];
    if (key == p.name) return static_cast<uint16_t>(p.id + check_axis(p.per_axis != 0));
  }
  for (size_t i = 0; i < gp_config_field_count; ++i) {
    const gp_config_field& f = gp_config_fields[i];
    if (key == lower(f.name)) return GP_PARAM_NATIVE_ID(f.id, check_axis(f.per_axis != 0));
  }
  throw Error(ErrorKind::usage, "unknown config name '" + name + "' (see `goniocal rig config list`)");
}

int32_t RigClient::config_get(const std::string& name, std::optional<uint8_t> axis) {
  return link_->config_get(param_id(name, axis));
}

int32_t RigClient::config_set(const std::string& name, int32_t value, std::optional<uint8_t> axis) {
  try {
    return link_->config_set(param_id(name, axis), value);
  } catch (const link::CommandRefused& e) {
    throw link::CommandRefused(e.command(), e.status(), e.bad_field(),
                               std::string(e.what()) + ": " + name + (axis ? " (" + axis_name(*axis) + ")" : "") +
                                   " = " + std::to_string(value));
  }
}

int RigClient::subscribe(std::function<void(const RigEvent&)> handler) {
  return link_->subscribe([this, handler = std::move(handler)](const link::Event& e) { handler(decode(e)); });
}

void RigClient::unsubscribe(int id) { link_->unsubscribe(id); }

std::optional<RigEvent> RigClient::next_event(std::chrono::milliseconds timeout) {
  auto event = link_->wait_event([](const link::Event&) { return true; }, timeout);
  if (!event) return std::nullopt;
  return decode(*event);
}

}  // namespace goniocal::rig
