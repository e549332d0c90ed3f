// `goniocal ports` and the `rig` command group with `rig info`. Other areas add their rig
// subcommands to the same group (app.get_subcommand("rig")) using rig_options.h.
#include <CLI/CLI.hpp>
#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>

#include "cli/commands.h"
#include "cli/rig_options.h"
#include "cli/style.h"
#include "rig/rig_client.h"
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
  // Which of them is a rig: the ones the udev rule linked as /dev/goniocal-rig-SERIAL. A link to
  // a port libserialport does not list (a pseudo-terminal) is shown too.
  const std::vector<transport::RigPort> rigs = transport::rig_ports();
  auto rig_link = [&rigs](const std::string& name) {
    std::error_code error;
    const std::string device = std::filesystem::canonical(name, error).string();
    for (const auto& r : rigs) {
      if (!error && r.device == device) return r.link;
    }
    return std::string();
  };
  for (const auto& r : rigs) {
    if (std::none_of(ports.begin(), ports.end(), [&](const auto& p) { return rig_link(p.name) == r.link; })) {
      transport::PortInfo p;
      p.name = r.device;
      p.kind = transport::is_pty(r.device) ? "pty" : "other";
      p.description = "not a port libserialport lists";
      ports.push_back(p);
    }
  }
  if (as_json) {
    json out = json::array();
    for (const auto& p : ports) {
      json j = {{"name", p.name}, {"description", p.description}, {"kind", p.kind}};
      j["usb_vid"] = p.usb_vid ? json(hex4(*p.usb_vid)) : json(nullptr);
      j["usb_pid"] = p.usb_pid ? json(hex4(*p.usb_pid)) : json(nullptr);
      j["manufacturer"] = p.manufacturer;
      j["product"] = p.product;
      j["serial_number"] = p.serial_number;
      const std::string link = rig_link(p.name);
      j["rig"] = !link.empty();
      j["rig_link"] = link.empty() ? json(nullptr) : json(link);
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
    const std::string link = rig_link(p.name);
    std::printf("%-20s %-9s %-9s %s%s\n", p.name.c_str(), p.kind.c_str(), usb.c_str(), p.description.c_str(),
                link.empty() ? "" : ("  [rig: " + link + "]").c_str());
  }
}

void print_info(RigPortOptions options, bool as_json) {
  options.port = transport::resolve_port(options.port);  // --port auto: the rig's own link
  auto rig = open_rig(options);
  const rig::RigStatus status = rig->status();
  const link::LinkHealth health = rig->health();
  json out = {{"port", options.port}, {"identity", rig_identity_json(rig->info())}, {"status", rig_status_json(status)}};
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
  for (size_t a = 0; a < rig->info().axes.size(); ++a) {
    const rig::AxisIdentity& axis = rig->info().axes[a];
    std::printf("axis %zu            %u counts/rev, soft limits %.4f .. %.4f deg\n", a, axis.counts_per_rev,
                axis.soft_limit_min_deg, axis.soft_limit_max_deg);
  }
  const json& s = out["status"];
  std::printf("state             %s, fault: %s, %u triggers, up %.1f s\n", status.state.c_str(), status.fault.c_str(),
              status.trigger_count, status.uptime_s);
  for (size_t a = 0; a < status.axes.size(); ++a) {
    const rig::AxisStatus& axis = status.axes[a];
    std::printf("axis %zu position   %d counts (%.4f deg)%s\n", a, axis.encoder_counts, axis.encoder_deg,
                axis.homed ? "" : ", not homed");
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
  command.add_option("--port,-p", options.port, "Serial device, pty path, tcp://HOST:PORT, or auto (the one /dev/goniocal-rig-SERIAL)")
      ->required();
  command.add_option("--baud", options.baud, "Baud rate (serial ports)")->capture_default_str();
  command.add_option("--parity", options.parity, "none, odd or even")->capture_default_str();
  command.add_option("--flow", options.flow, "none, rtscts or xonxoff")->capture_default_str();
  command.add_option("--timeout-ms", options.timeout_ms, "Reply timeout per request")
      ->capture_default_str()
      ->check(CLI::Range(10, 600000));
}

std::unique_ptr<rig::RigClient> open_rig(const RigPortOptions& options) {
  link::LinkOptions link_options;
  link_options.serial.baud = options.baud;
  link_options.serial.parity = transport::parse_parity(options.parity);
  link_options.serial.flow = transport::parse_flow_control(options.flow);
  link_options.request_timeout = std::chrono::milliseconds(options.timeout_ms);
  link_options.connect_timeout = std::chrono::milliseconds(std::max(1500, options.timeout_ms));
  return rig::RigClient::open(transport::resolve_port(options.port), link_options);
}

json rig_identity_json(const rig::RigIdentity& id) {
  json axes = json::array();
  for (size_t a = 0; a < id.axes.size(); ++a) {
    const rig::AxisIdentity& axis = id.axes[a];
    axes.push_back({{"axis", rig::axis_name(static_cast<uint8_t>(a))},
                    {"counts_per_rev", axis.counts_per_rev},
                    {"soft_limit_min_counts", axis.soft_limit_min_counts},
                    {"soft_limit_max_counts", axis.soft_limit_max_counts},
                    {"soft_limit_min_deg", axis.soft_limit_min_deg},
                    {"soft_limit_max_deg", axis.soft_limit_max_deg}});
  }
  char hash[11];
  std::snprintf(hash, sizeof hash, "0x%08X", id.message_table_hash);
  return {{"protocol_version", id.protocol_version},
          {"firmware_version", id.firmware_version},
          {"build_id", id.build_id},
          {"board", id.board},
          {"mcu_id", id.mcu_id},
          {"capabilities", id.capabilities},
          {"message_table_hash", hash},
          {"message_table_matches", id.message_table_matches},
          {"tick_hz", id.tick_hz},
          {"axes", axes}};
}

json rig_status_json(const rig::RigStatus& s) {
  json axes = json::array();
  for (size_t a = 0; a < s.axes.size(); ++a) {
    const rig::AxisStatus& x = s.axes[a];
    axes.push_back({{"axis", rig::axis_name(static_cast<uint8_t>(a))},
                    {"encoder_counts", x.encoder_counts},
                    {"encoder_deg", x.encoder_deg},
                    {"commanded_counts", x.commanded_counts},
                    {"homed", x.homed},
                    {"moving", x.moving},
                    {"settled", x.settled}});
  }
  return {{"state", s.state},
          {"fault", s.fault},
          {"fault_axis", rig::axis_name(s.fault_axis)},
          {"axes", axes},
          {"uptime_s", s.uptime_s},
          {"trigger_count", s.trigger_count},
          {"mcu_link",
           {{"crc_errors", s.mcu_link.crc_errors},
            {"framing_errors", s.mcu_link.framing_errors},
            {"retransmits", s.mcu_link.retransmits},
            {"duplicates", s.mcu_link.duplicates},
            {"out_of_order", s.mcu_link.out_of_order}}}};
}

void add_rig_commands(CLI::App& app, int& exit_code) {
  auto* ports = app.add_subcommand("ports", "List serial ports with USB VID:PID and description, and which is a rig (/dev/goniocal-rig-SERIAL)");
  auto ports_json = std::make_shared<bool>(false);
  ports->add_flag("--json", *ports_json, "Print a JSON array of {name, description, kind, usb_vid, usb_pid, ...}");
  examples(ports, {"goniocal ports                     # a rig shows as [rig: /dev/goniocal-rig-SERIAL]", "goniocal ports --json"});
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
  info->add_flag("--json", *info_json,
                 "Print JSON {port, identity, status, host_link}; status as `rig status --json` prints it");
  examples(info, {"goniocal rig info --port /dev/ttyUSB0", "goniocal rig info --port tcp://127.0.0.1:5555 --json"});
  info->callback([&exit_code, info_options, info_json] {
    print_info(*info_options, *info_json);
    exit_code = 0;
  });
}

}  // namespace goniocal::cli
