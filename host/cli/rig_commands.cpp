// `goniocal ports` and the `rig` command group with `rig info`. Other areas add their rig
// subcommands to the same group (app.get_subcommand("rig")) using rig_options.h.
#include <CLI/CLI.hpp>
#include <cstdio>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>

#include "cli/commands.h"
#include "cli/rig_options.h"
#include "cli/style.h"
#include "link/rig_link.h"
#include "transport/transport.h"

namespace goniocal::cli {
namespace {

using nlohmann::json;

std::string hex4(int v) {
  char buf[8];
  std::snprintf(buf, sizeof buf, "%04x", v & 0xFFFF);
  return buf;
}

void print_ports(bool as_json) {
  auto ports = transport::list_serial_ports();
  if (as_json) {
    json out = json::array();
    for (const auto& p : ports) {
      json j = {{"name", p.name}, {"description", p.description}, {"kind", p.kind}};
      j["usb_vid"] = p.usb_vid ? json(hex4(*p.usb_vid)) : json(nullptr);
      j["usb_pid"] = p.usb_pid ? json(hex4(*p.usb_pid)) : json(nullptr);
      j["manufacturer"] = p.manufacturer;
      j["product"] = p.product;
      j["serial_number"] = p.serial_number;
      out.push_back(j);
    }
    std::printf("%s\n", out.dump(2).c_str());
    return;
  }
  if (ports.empty()) {
    std::printf("no serial ports found (pseudo-terminals are not listed)\n");
    return;
  }
  for (const auto& p : ports) {
    std::string usb = p.usb_vid && p.usb_pid ? hex4(*p.usb_vid) + ":" + hex4(*p.usb_pid) : "-";
    std::printf("%-20s %-9s %-9s %s\n", p.name.c_str(), p.kind.c_str(), usb.c_str(), p.description.c_str());
  }
}

json identity_json(const gp_identify_reply& id) {
  char mcu[2 * GP_MCU_ID_SIZE + 1] = {};
  for (unsigned i = 0; i < GP_MCU_ID_SIZE; ++i) std::snprintf(mcu + 2 * i, 3, "%02x", id.mcu_id[i]);
  char hash[11];
  std::snprintf(hash, sizeof hash, "0x%08X", id.message_table_hash);
  json axes = json::array();
  for (unsigned a = 0; a < id.axis_count && a < GP_AXIS_COUNT; ++a) {
    axes.push_back({{"axis", a},
                    {"counts_per_rev", id.counts_per_rev[a]},
                    {"soft_limit_min_counts", id.soft_limit_min[a]},
                    {"soft_limit_max_counts", id.soft_limit_max[a]},
                    {"soft_limit_min_deg", link::counts_to_degrees(id.soft_limit_min[a], id.counts_per_rev[a])},
                    {"soft_limit_max_deg", link::counts_to_degrees(id.soft_limit_max[a], id.counts_per_rev[a])}});
  }
  return {{"protocol_version", std::to_string(id.protocol_major) + "." + std::to_string(id.protocol_minor)},
          {"firmware_version", link::text_field(id.firmware_version, sizeof id.firmware_version)},
          {"build_id", link::text_field(id.build_id, sizeof id.build_id)},
          {"board", link::text_field(id.board_name, sizeof id.board_name)},
          {"mcu_id", mcu},
          {"capabilities", id.capabilities},
          {"message_table_hash", hash},
          {"message_table_matches", id.message_table_hash == gp_message_table_hash()},
          {"tick_hz", id.tick_hz},
          {"axes", axes}};
}

json status_json(const gp_status_reply& s, const gp_identify_reply& id) {
  json axes = json::array();
  for (unsigned a = 0; a < GP_AXIS_COUNT; ++a) {
    axes.push_back({{"axis", a},
                    {"commanded_counts", s.commanded[a]},
                    {"encoder_counts", s.encoder[a]},
                    {"encoder_deg", link::counts_to_degrees(s.encoder[a], id.counts_per_rev[a])},
                    {"homed", (s.axis_flags[a] & GP_AXIS_HOMED) != 0},
                    {"moving", (s.axis_flags[a] & GP_AXIS_MOVING) != 0},
                    {"settled", (s.axis_flags[a] & GP_AXIS_SETTLED) != 0}});
  }
  return {{"state", gp_state_name(s.state)},
          {"fault", gp_fault_name(s.fault_cause)},
          {"uptime_s", id.tick_hz ? static_cast<double>(s.uptime_ticks) / id.tick_hz : 0.0},
          {"trigger_count", s.trigger_count},
          {"axes", axes},
          {"mcu_link", {{"crc_errors", s.crc_errors}, {"framing_errors", s.framing_errors},
                        {"retransmits", s.retransmits}, {"duplicates", s.duplicates},
                        {"out_of_order", s.out_of_order}}}};
}

void print_info(const RigPortOptions& options, bool as_json) {
  auto rig = open_rig(options);
  gp_identify_reply id = rig->identity();
  gp_status_reply status = rig->get_status();
  link::LinkHealth health = rig->health();
  json out = {{"port", options.port}, {"identity", identity_json(id)}, {"status", status_json(status, id)}};
  out["host_link"] = {{"crc_errors", health.host.crc_errors}, {"framing_errors", health.host.framing_errors},
                      {"retransmits", health.host.retransmits}, {"duplicates", health.host.duplicates},
                      {"out_of_order", health.host.out_of_order}};
  if (as_json) {
    std::printf("%s\n", out.dump(2).c_str());
    return;
  }
  const json& i = out["identity"];
  std::printf("port              %s\n", options.port.c_str());
  std::printf("board             %s (MCU id %s)\n", i["board"].get<std::string>().c_str(),
              i["mcu_id"].get<std::string>().c_str());
  std::printf("firmware          %s, build %s\n", i["firmware_version"].get<std::string>().c_str(),
              i["build_id"].get<std::string>().c_str());
  std::printf("protocol          %s, message table %s%s\n", i["protocol_version"].get<std::string>().c_str(),
              i["message_table_hash"].get<std::string>().c_str(),
              i["message_table_matches"].get<bool>() ? "" : " (differs from this host's)");
  for (const json& a : i["axes"]) {
    std::printf("axis %d            %u counts/rev, soft limits %.4f .. %.4f deg\n", a["axis"].get<int>(),
                a["counts_per_rev"].get<unsigned>(), a["soft_limit_min_deg"].get<double>(),
                a["soft_limit_max_deg"].get<double>());
  }
  const json& s = out["status"];
  std::printf("state             %s, fault: %s, %u triggers, up %.1f s\n", s["state"].get<std::string>().c_str(),
              s["fault"].get<std::string>().c_str(), s["trigger_count"].get<unsigned>(), s["uptime_s"].get<double>());
  for (const json& a : s["axes"]) {
    std::printf("axis %d position   %d counts (%.4f deg)%s\n", a["axis"].get<int>(), a["encoder_counts"].get<int>(),
                a["encoder_deg"].get<double>(), a["homed"].get<bool>() ? "" : ", not homed");
  }
  auto link_line = [](const char* who, const json& c) {
    const std::string label = std::string("link (") + who + ")";
    std::printf("%-18s%u CRC errors, %u framing errors, %u retransmits, %u duplicates\n", label.c_str(),
                c["crc_errors"].get<unsigned>(),
                c["framing_errors"].get<unsigned>(), c["retransmits"].get<unsigned>(), c["duplicates"].get<unsigned>());
  };
  link_line("host", out["host_link"]);
  link_line("rig", s["mcu_link"]);
}

}  // namespace

void add_rig_port_options(CLI::App& command, RigPortOptions& options) {
  command.add_option("--port,-p", options.port, "Serial device, pty path or tcp://HOST:PORT")->required();
  command.add_option("--baud", options.baud, "Baud rate (serial ports)")->capture_default_str();
  command.add_option("--parity", options.parity, "none, odd or even")->capture_default_str();
  command.add_option("--flow", options.flow, "none, rtscts or xonxoff")->capture_default_str();
  command.add_option("--timeout-ms", options.timeout_ms, "Reply timeout per request")
      ->capture_default_str()
      ->check(CLI::Range(10, 600000));
}

std::unique_ptr<link::RigLink> open_rig(const RigPortOptions& options) {
  link::LinkOptions link_options;
  link_options.serial.baud = options.baud;
  link_options.serial.parity = transport::parse_parity(options.parity);
  link_options.serial.flow = transport::parse_flow_control(options.flow);
  link_options.request_timeout = std::chrono::milliseconds(options.timeout_ms);
  link_options.connect_timeout = std::chrono::milliseconds(std::max(1500, options.timeout_ms));
  return link::RigLink::open(options.port, link_options);
}

void add_rig_commands(CLI::App& app, int& exit_code) {
  auto* ports = app.add_subcommand("ports", "List serial ports with USB VID:PID and description");
  auto ports_json = std::make_shared<bool>(false);
  ports->add_flag("--json", *ports_json, "Print a JSON array of {name, description, kind, usb_vid, usb_pid, ...}");
  examples(ports, {"goniocal ports", "goniocal ports --json"});
  ports->callback([&exit_code, ports_json] {
    print_ports(*ports_json);
    exit_code = 0;
  });

  auto* rig = app.add_subcommand("rig", "Talk to the rig controller (firmware or emulator)");
  rig->require_subcommand(1);
  auto* info = rig->add_subcommand("info", "Identify the rig: versions, board, axes, state, link health");
  auto info_options = std::make_shared<RigPortOptions>();
  auto info_json = std::make_shared<bool>(false);
  add_rig_port_options(*info, *info_options);
  info->add_flag("--json", *info_json, "Print JSON {port, identity, status, host_link}");
  examples(info, {"goniocal rig info --port /dev/ttyUSB0", "goniocal rig info --port tcp://127.0.0.1:5555 --json"});
  info->callback([&exit_code, info_options, info_json] {
    print_info(*info_options, *info_json);
    exit_code = 0;
  });
}

}  // namespace goniocal::cli
