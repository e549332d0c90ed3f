// RigClient: see rig_client.h.
#include "rig/rig_client.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>

extern "C" {
#include "rig/config.h"  // the firmware's own field table (firmware/include)
}

namespace goniocal::rig {
namespace {

// CONFIG_GET/SET ids with this bit address the firmware's field table directly:
// 0x8000 | field_id << 4 | axis (firmware/core/dispatch.c).
constexpr uint16_t kNativeParam = 0x8000;

struct ProtocolParam {
  const char* name;
  uint16_t id;
  bool per_axis;
  const char* unit;
  const char* summary;
};

const ProtocolParam kProtocolParams[] = {
    {"settle_window_counts", GP_PARAM_SETTLE_WINDOW_COUNTS, false, "counts", "|encoder - target| that counts as settled (both axes)"},
    {"settle_time_ms", GP_PARAM_SETTLE_TIME_MS, false, "ms", "time inside the window before SETTLED"},
    {"settle_timeout_ms", GP_PARAM_SETTLE_TIMEOUT_MS, false, "ms", "no settle within this: fault"},
    {"trigger_pulse_us", GP_PARAM_TRIGGER_PULSE_US, false, "us", "camera trigger pulse width"},
    {"heartbeat_timeout_ms", GP_PARAM_HEARTBEAT_TIMEOUT_MS, false, "ms", "0 disables; host silent this long while moving: fault"},
    {"max_velocity_cps", GP_PARAM_MAX_VELOCITY_CPS, true, "counts/s", "top speed"},
    {"acceleration_cps2", GP_PARAM_ACCELERATION_CPS2, true, "counts/s^2", "acceleration and deceleration"},
    {"following_error_counts", GP_PARAM_FOLLOWING_ERROR_COUNTS, true, "counts", "|encoder - commanded| beyond this while moving: fault"},
    {"soft_limit_min", GP_PARAM_SOFT_LIMIT_MIN, true, "counts", "lowest target"},
    {"soft_limit_max", GP_PARAM_SOFT_LIMIT_MAX, true, "counts", "highest target"},
};

std::string lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return s;
}

std::array<double, 2> to_deg(const RigClient& rig, const int32_t counts[2]) {
  return {rig.counts_to_deg(kPsi, counts[0]), rig.counts_to_deg(kPhi, counts[1])};
}

}  // namespace

std::string fault_name(uint8_t cause) { return gp_fault_name(cause); }

std::string axis_name(uint8_t axis) { return axis == kPsi ? "psi" : axis == kPhi ? "phi" : "none"; }

RigFault::RigFault(const FaultReport& report)
    : Error(ErrorKind::rig_fault,
            [&] {
              char text[200];
              std::snprintf(text, sizeof text, "rig fault: %s (axis %s) at psi %.6f deg, phi %.6f deg",
                            report.name.c_str(), axis_name(report.axis).c_str(), report.deg[0], report.deg[1]);
              return std::string(text);
            }()),
      report_(report) {}

RigClient::RigClient(std::unique_ptr<link::RigLink> link, ClientOptions options)
    : link_(std::move(link)), options_(options), identity_(link_->identity()) {}

std::unique_ptr<RigClient> RigClient::open(const std::string& port, const link::LinkOptions& link,
                                           ClientOptions options) {
  return std::make_unique<RigClient>(link::RigLink::open(port, link), options);
}

double RigClient::counts_to_deg(uint8_t axis, int64_t counts) const {
  return static_cast<double>(counts) * 360.0 / identity_.counts_per_rev[axis];
}

int32_t RigClient::deg_to_counts(uint8_t axis, double deg) const {
  const double counts = std::round(deg / 360.0 * identity_.counts_per_rev[axis]);
  if (!(std::abs(counts) < 2147483647.0)) {
    throw Error(ErrorKind::bad_input, "angle " + std::to_string(deg) + " deg is out of range");
  }
  return static_cast<int32_t>(counts);
}

RigStatus RigClient::status() {
  RigStatus s;
  s.raw = link_->get_status();
  s.state = gp_state_name(s.raw.state);
  s.fault = fault_name(s.raw.fault_cause);
  s.fault_axis = s.raw.fault_axis;
  for (uint8_t a = 0; a < 2; ++a) {
    AxisStatus& axis = s.axes[a];
    axis.commanded_counts = s.raw.commanded[a];
    axis.encoder_counts = s.raw.encoder[a];
    axis.encoder_deg = counts_to_deg(a, s.raw.encoder[a]);
    axis.homed = (s.raw.axis_flags[a] & GP_AXIS_HOMED) != 0;
    axis.moving = (s.raw.axis_flags[a] & GP_AXIS_MOVING) != 0;
    axis.settled = (s.raw.axis_flags[a] & GP_AXIS_SETTLED) != 0;
  }
  s.uptime_s = identity_.tick_hz ? static_cast<double>(s.raw.uptime_ticks) / identity_.tick_hz : 0.0;
  s.trigger_count = s.raw.trigger_count;
  return s;
}

RigEvent RigClient::decode(const link::Event& event) const {
  RigEvent out;
  const double tick_s = identity_.tick_hz ? 1.0 / identity_.tick_hz : 0.0;
  if (const auto* h = std::get_if<gp_homed_event>(&event.data)) {
    out.type = "homed";
    out.axis = h->axis;
  } else if (const auto* s = std::get_if<gp_settled_event>(&event.data)) {
    out.type = "settled";
    Settled settled;
    std::copy(std::begin(s->encoder), std::end(s->encoder), settled.counts.begin());
    settled.deg = to_deg(*this, s->encoder);
    settled.settle_time_s = s->settle_time_ticks * tick_s;
    out.settled = settled;
  } else if (const auto* t = std::get_if<gp_triggered_event>(&event.data)) {
    out.type = "triggered";
    Triggered triggered;
    triggered.trigger_count = t->trigger_count;
    std::copy(std::begin(t->encoder), std::end(t->encoder), triggered.counts.begin());
    triggered.deg = to_deg(*this, t->encoder);
    triggered.settle_time_s = t->settle_time_ticks * tick_s;
    triggered.timestamp_ticks = t->timestamp_ticks;
    triggered.timestamp_s = static_cast<double>(t->timestamp_ticks) * tick_s;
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

link::Event RigClient::wait_for(uint8_t type, const std::function<bool(const link::Event&)>& also) {
  const auto deadline = std::chrono::steady_clock::now() + options_.motion_timeout;
  uint32_t token = 1;
  for (;;) {
    auto event = link_->wait_event(
        [&](const link::Event& e) {
          return e.type == GP_MSG_EVENT_FAULT || (e.type == type && (!also || also(e)));
        },
        options_.heartbeat_interval);
    if (event) {
      if (event->type == GP_MSG_EVENT_FAULT) throw RigFault(*decode(*event).fault);
      return *event;
    }
    if (std::chrono::steady_clock::now() > deadline) {
      throw Error(ErrorKind::communication,
                  std::string("no ") + gp_message_name(type) + " event from the rig within " +
                      std::to_string(options_.motion_timeout.count()) + " ms");
    }
    (void)link_->heartbeat(token++);  // keeps a HEARTBEAT_TIMEOUT watch satisfied
  }
}

void RigClient::home(uint8_t axis_mask) {
  link_->clear_events();
  link_->home(axis_mask);
  for (uint8_t axis = 0; axis < 2; ++axis) {
    if (!(axis_mask & (1u << axis))) continue;
    wait_for(GP_MSG_EVENT_HOMED, [axis](const link::Event& e) {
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
    link_->move(m);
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
  result.settled = decode(wait_for(GP_MSG_EVENT_SETTLED)).settled;
  if (request.trigger_when_settled) result.triggered = decode(wait_for(GP_MSG_EVENT_TRIGGERED)).triggered;
  return result;
}

Triggered RigClient::trigger() {
  link_->clear_events();
  link_->trigger();
  return *decode(wait_for(GP_MSG_EVENT_TRIGGERED)).triggered;
}

void RigClient::stop() { link_->stop(); }
void RigClient::clear_fault() { link_->clear_fault(); }

std::vector<RigClient::ConfigName> RigClient::config_names() {
  std::vector<ConfigName> names;
  for (const ProtocolParam& p : kProtocolParams) names.push_back({p.name, p.unit, p.summary, p.per_axis});
  for (const rig_config_field_info* f = rig_config_fields(); f->id != 0; ++f) {
    names.push_back({f->name, f->unit,
                     "firmware field " + std::to_string(f->id) + ", " + std::to_string(f->min) + ".." +
                         std::to_string(f->max) + ", default " + std::to_string(f->default_value),
                     f->per_axis != 0});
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
  for (const ProtocolParam& p : kProtocolParams) {
    if (key == p.name) return static_cast<uint16_t>(p.id + check_axis(p.per_axis));
  }
  for (const rig_config_field_info* f = rig_config_fields(); f->id != 0; ++f) {
    if (key == lower(f->name)) {
      return static_cast<uint16_t>(kNativeParam | (f->id << 4) | check_axis(f->per_axis != 0));
    }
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
