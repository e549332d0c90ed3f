// RigLink's typed commands (one per command in protocol/SPEC.md 6.5).
#include "link/rig_link.h"

namespace goniocal::link {

namespace {

template <typename Body>
Body typed(RigLink& rig, uint8_t type, const gp_layout* request_layout, const void* request,
           const gp_layout* reply_layout) {
  uint8_t payload[GP_MAX_PAYLOAD];
  size_t len = request_layout != nullptr ? gp_encode(request_layout, request, payload, sizeof payload) : 0;
  Reply reply = rig.request(type, {payload, len});
  const std::string name = gp_message_name(type);
  if (reply.status != GP_STATUS_OK) {
    std::string field;
    if (reply.bad_field != 0 && request_layout != nullptr && reply.bad_field <= request_layout->field_count) {
      field = " (field '" + std::string(request_layout->fields[reply.bad_field - 1].name) + "')";
    }
    const std::string hint = reply.status == GP_STATUS_NOT_HOMED ? ": home first (goniocal rig home --port " + rig.port() + ")" : "";
    throw CommandRefused(type, reply.status, reply.bad_field,
                         "the rig at " + rig.port() + " refused " + name + ": " + gp_status_name(reply.status) + field + hint);
  }
  Body body{};
  // A peer of an older minor version sends the fields its version has (SPEC.md 7).
  const uint8_t minor = type == GP_MSG_IDENTIFY ? 0 : rig.identity().protocol_minor;
  if (reply_layout != nullptr &&
      gp_decode_for_minor(reply_layout, minor, reply.body.data(), reply.body.size(), &body, nullptr) != GP_STATUS_OK) {
    throw Error(ErrorKind::communication, "the rig at " + rig.port() + " sent a short reply to " + name);
  }
  return body;
}

struct Empty {};

}  // namespace

gp_identify_reply RigLink::identify() {
  auto id = typed<gp_identify_reply>(*this, GP_MSG_IDENTIFY, nullptr, nullptr, &gp_identify_reply_layout);
  remember_identity(id);
  return id;
}
gp_status_reply RigLink::get_status() {
  return typed<gp_status_reply>(*this, GP_MSG_GET_STATUS, nullptr, nullptr, &gp_status_reply_layout);
}
int32_t RigLink::config_get(uint16_t param) {
  gp_config_get_request r{param};
  return typed<gp_config_reply>(*this, GP_MSG_CONFIG_GET, &gp_config_get_request_layout, &r, &gp_config_reply_layout).value;
}
int32_t RigLink::config_set(uint16_t param, int32_t value) {
  gp_config_set_request r{param, value};
  return typed<gp_config_reply>(*this, GP_MSG_CONFIG_SET, &gp_config_set_request_layout, &r, &gp_config_reply_layout).value;
}
void RigLink::home(uint8_t axis_mask) {
  gp_home_request r{axis_mask};
  typed<Empty>(*this, GP_MSG_HOME, &gp_home_request_layout, &r, nullptr);
}
void RigLink::move(const gp_move_request& move) {
  typed<Empty>(*this, GP_MSG_MOVE, &gp_move_request_layout, &move, nullptr);
}
void RigLink::stop() { typed<Empty>(*this, GP_MSG_STOP, nullptr, nullptr, nullptr); }
void RigLink::trigger() { typed<Empty>(*this, GP_MSG_TRIGGER, nullptr, nullptr, nullptr); }
void RigLink::clear_fault() { typed<Empty>(*this, GP_MSG_CLEAR_FAULT, nullptr, nullptr, nullptr); }
uint32_t RigLink::heartbeat(uint32_t token) {
  gp_heartbeat r{token};
  return typed<gp_heartbeat>(*this, GP_MSG_HEARTBEAT, &gp_heartbeat_layout, &r, &gp_heartbeat_layout).token;
}
void RigLink::enter_bootloader() {
  gp_enter_bootloader_request r{GP_BOOTLOADER_MAGIC};
  typed<Empty>(*this, GP_MSG_ENTER_BOOTLOADER, &gp_enter_bootloader_request_layout, &r, nullptr);
}

std::string text_field(const char* field, size_t size) {
  size_t n = 0;
  while (n < size && field[n] != '\0') ++n;
  return std::string(field, n);
}

}  // namespace goniocal::link
