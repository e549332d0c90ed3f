// `goniocal rig status|home|move|trigger|config|clear-fault|stop|watch` and `goniocal emulator`.
// Thin: every command opens the rig (rig_options.h), calls rig::RigClient and prints text or,
// with --json, one JSON document (watch: one JSON object per line).
#include <CLI/CLI.hpp>
#include <chrono>
#include <cstdio>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "cli/commands.h"
#include "cli/rig_options.h"
#include "cli/style.h"
#include "emulator_cli.h"
#include "rig/rig_client.h"

namespace goniocal::cli {
namespace {

using nlohmann::json;

std::optional<uint8_t> parse_axis(const std::string& text) {
  if (text.empty()) return std::nullopt;
  if (text == "psi" || text == "0") return rig::kPsi;
  if (text == "phi" || text == "1") return rig::kPhi;
  throw Error(ErrorKind::usage, "--axis must be psi or phi, not '" + text + "'");
}

uint8_t parse_axis_mask(const std::string& text) {
  if (text == "both") return rig::kBothAxes;
  return static_cast<uint8_t>(1u << *parse_axis(text));
}

json pair_json(const std::array<int32_t, 2>& counts, const std::array<double, 2>& deg) {
  return {{"psi", {{"counts", counts[0]}, {"deg", deg[0]}}}, {"phi", {{"counts", counts[1]}, {"deg", deg[1]}}}};
}

json settled_json(const rig::Settled& s) {
  return {{"position", pair_json(s.counts, s.deg)}, {"settle_time_s", s.settle_time_s}};
}

json triggered_json(const rig::Triggered& t) {
  return {{"trigger_count", t.trigger_count},
          {"latched", pair_json(t.counts, t.deg)},
          {"settle_time_s", t.settle_time_s},
          {"timestamp_ticks", t.timestamp_ticks},
          {"timestamp_s", t.timestamp_s}};
}

json fault_json(const rig::FaultReport& f) {
  return {{"cause", f.name}, {"cause_code", f.cause}, {"axis", rig::axis_name(f.axis)},
          {"position", pair_json(f.counts, f.deg)}};
}

json event_json(const rig::RigEvent& e) {
  json j = {{"event", e.type}};
  if (e.type == "homed") j["axis"] = rig::axis_name(e.axis);
  if (e.settled) j.update(settled_json(*e.settled));
  if (e.triggered) j.update(triggered_json(*e.triggered));
  if (e.fault) j.update(fault_json(*e.fault));
  return j;
}

void print(const json& j, bool as_json, const std::string& text) {
  if (as_json) {
    std::printf("%s\n", j.dump(2).c_str());
  } else {
    std::printf("%s\n", text.c_str());
  }
}

std::string position_text(const std::array<double, 2>& deg, const std::array<int32_t, 2>& counts) {
  char text[160];
  std::snprintf(text, sizeof text, "psi %.6f deg (%d counts), phi %.6f deg (%d counts)", deg[0], counts[0],
                deg[1], counts[1]);
  return text;
}

// One subcommand of `rig` with the port options and --json; returns its shared state.
struct Common {
  RigPortOptions port;
  bool json = false;
};

std::shared_ptr<Common> add_common(CLI::App& sub, const std::string& json_help) {
  auto common = std::make_shared<Common>();
  add_rig_port_options(sub, common->port);
  sub.add_flag("--json", common->json, json_help);
  return common;
}

void add_status(CLI::App& rig, int& exit_code) {
  auto* sub = rig.add_subcommand("status", "State, positions, homed flags, fault, counters, uptime");
  auto c = add_common(*sub, "Print JSON {state, fault, fault_axis, axes: [{axis, ...}], uptime_s, trigger_count, mcu_link}");
  examples(sub, {"goniocal rig status --port /dev/ttyUSB0", "goniocal rig status -p /dev/pts/5 --json"});
  sub->callback([&exit_code, c] {
    rig::RigStatus s = open_rig(c->port)->status();
    std::string text = "state " + s.state + ", fault: " + s.fault;
    for (uint8_t a = 0; a < 2; ++a) {
      char line[160];
      std::snprintf(line, sizeof line, "\n%s  %.6f deg (%d counts, commanded %d)%s%s", rig::axis_name(a).c_str(),
                    s.axes[a].encoder_deg, s.axes[a].encoder_counts, s.axes[a].commanded_counts,
                    s.axes[a].homed ? "" : ", not homed", s.axes[a].settled ? ", settled" : "");
      text += line;
    }
    text += "\nuptime " + std::to_string(s.uptime_s) + " s, " + std::to_string(s.trigger_count) + " triggers";
    print(rig_status_json(s), c->json, text);
    exit_code = s.faulted ? static_cast<int>(ErrorKind::rig_fault) : 0;
  });
}

void add_home(CLI::App& rig, int& exit_code) {
  auto* sub = rig.add_subcommand("home", "Home axes to their index pulse (waits for HOMED)");
  auto c = add_common(*sub, "Print JSON {homed: [axes], status}");
  auto axis = std::make_shared<std::string>("both");
  sub->add_option("--axis", *axis, "psi, phi or both")->capture_default_str();
  examples(sub, {"goniocal rig home --port /dev/ttyUSB0", "goniocal rig home --port /dev/ttyUSB0 --axis psi"});
  sub->callback([&exit_code, c, axis] {
    auto client = open_rig(c->port);
    const uint8_t mask = parse_axis_mask(*axis);
    client->home(mask);
    rig::RigStatus s = client->status();
    json homed = json::array();
    for (uint8_t a = 0; a < 2; ++a) {
      if (mask & (1u << a)) homed.push_back(rig::axis_name(a));
    }
    print({{"homed", homed}, {"status", rig_status_json(s)}}, c->json, "homed " + *axis);
    exit_code = 0;
  });
}

void add_move(CLI::App& rig, int& exit_code) {
  auto* sub = rig.add_subcommand("move", "Move to an angle (degrees from the index) or a count; waits for SETTLED");
  auto c = add_common(*sub, "Print JSON {settled: {position, settle_time_s}, triggered: {...}}");
  struct Args {
    std::optional<double> psi, phi;
    bool counts = false, relative = false, no_wait = false, trigger = false;
  };
  auto args = std::make_shared<Args>();
  sub->add_option("--psi", args->psi, "Target of the outer axis (degrees, or counts with --counts)");
  sub->add_option("--phi", args->phi, "Target of the inner axis (degrees, or counts with --counts)");
  sub->add_flag("--counts", args->counts, "Targets are encoder counts");
  sub->add_flag("--relative", args->relative, "Targets are offsets from the current targets");
  sub->add_flag("--no-wait", args->no_wait, "Return once the rig accepted the move");
  sub->add_flag("--trigger", args->trigger, "Fire the camera trigger when settled (waits for TRIGGERED)");
  examples(sub, {"goniocal rig move --port /dev/ttyUSB0 --psi 5 --phi -3",
                 "goniocal rig move --port /dev/ttyUSB0 --psi 0.5 --relative --trigger --json"});
  sub->callback([&exit_code, c, args] {
    if (args->no_wait && args->trigger) throw Error(ErrorKind::usage, "--trigger waits: drop --no-wait");
    rig::MoveRequest request;
    request.target = {args->psi, args->phi};
    request.in_counts = args->counts;
    request.relative = args->relative;
    request.trigger_when_settled = args->trigger;
    auto client = open_rig(c->port);
    rig::MoveResult result = client->move(request, !args->no_wait);
    json j = json::object();
    std::string text = "move accepted";
    if (result.settled) {
      j["settled"] = settled_json(*result.settled);
      text = "settled at " + position_text(result.settled->deg, result.settled->counts) + " after " +
             std::to_string(result.settled->settle_time_s) + " s";
    }
    if (result.triggered) {
      j["triggered"] = triggered_json(*result.triggered);
      text += "\ntrigger " + std::to_string(result.triggered->trigger_count) + " latched " +
              position_text(result.triggered->deg, result.triggered->counts);
    }
    print(j, c->json, text);
    exit_code = 0;
  });
}

void add_trigger(CLI::App& rig, int& exit_code) {
  auto* sub = rig.add_subcommand("trigger", "Fire the camera trigger now; waits for TRIGGERED (exposure confirmed)");
  auto c = add_common(*sub, "Print JSON {trigger_count, latched, settle_time_s, timestamp_ticks, timestamp_s}");
  examples(sub, {"goniocal rig trigger --port /dev/ttyUSB0"});
  sub->callback([&exit_code, c] {
    rig::Triggered t = open_rig(c->port)->trigger();
    print(triggered_json(t), c->json,
          "trigger " + std::to_string(t.trigger_count) + " latched " + position_text(t.deg, t.counts));
    exit_code = 0;
  });
}

void add_config(CLI::App& rig, int& exit_code) {
  auto* config = rig.add_subcommand("config", "Read or write the rig's configuration");
  config->require_subcommand(1);
  auto* list = config->add_subcommand("list", "List configuration names (protocol parameters and firmware fields)");
  auto list_json = std::make_shared<bool>(false);
  list->add_flag("--json", *list_json, "Print a JSON array of {name, unit, per_axis, summary}");
  examples(list, {"goniocal rig config list"});
  list->callback([&exit_code, list_json] {
    json out = json::array();
    std::string text;
    for (const auto& n : rig::RigClient::config_names()) {
      out.push_back({{"name", n.name}, {"unit", n.unit}, {"per_axis", n.per_axis}, {"summary", n.summary}});
      text += n.name + (n.per_axis ? " (per axis)" : "") + " [" + n.unit + "]: " + n.summary + "\n";
    }
    if (!text.empty()) text.pop_back();
    print(out, *list_json, text);
    exit_code = 0;
  });
  for (const bool set : {false, true}) {
    auto* sub = config->add_subcommand(set ? "set" : "get", set ? "Write one value (validated by the rig)" : "Read one value");
    auto c = add_common(*sub, "Print JSON {name, axis, value}");
    auto name = std::make_shared<std::string>();
    auto axis = std::make_shared<std::string>();
    auto value = std::make_shared<int32_t>(0);
    sub->add_option("name", *name, "A name from `goniocal rig config list`")->required();
    if (set) sub->add_option("value", *value, "The new value (integer, in the name's unit)")->required();
    sub->add_option("--axis", *axis, "psi or phi, for per-axis names");
    if (set) examples(sub, {"goniocal rig config set max_velocity_cps 20000 --axis psi --port /dev/ttyUSB0"});
    else examples(sub, {"goniocal rig config get max_velocity_cps --axis psi --port /dev/ttyUSB0"});
    sub->callback([&exit_code, c, name, axis, value, set] {
      auto client = open_rig(c->port);
      const std::optional<uint8_t> a = parse_axis(*axis);
      const int32_t now = set ? client->config_set(*name, *value, a) : client->config_get(*name, a);
      print({{"name", *name}, {"axis", a ? json(rig::axis_name(*a)) : json(nullptr)}, {"value", now}}, c->json,
            *name + (a ? " " + rig::axis_name(*a) : std::string()) + " = " + std::to_string(now));
      exit_code = 0;
    });
  }
}

void add_clear_fault(CLI::App& rig, int& exit_code) {
  auto* sub = rig.add_subcommand("clear-fault", "Leave the latched fault state (refused while E-stop/driver fault persist)");
  auto c = add_common(*sub, "Print JSON {cleared, status}");
  examples(sub, {"goniocal rig clear-fault --port /dev/ttyUSB0"});
  sub->callback([&exit_code, c] {
    auto client = open_rig(c->port);
    client->clear_fault();
    print({{"cleared", true}, {"status", rig_status_json(client->status())}}, c->json, "fault cleared");
    exit_code = 0;
  });
  auto* stop = rig.add_subcommand("stop", "Decelerate all axes to a stop");
  auto s = add_common(*stop, "Print JSON {stopped}");
  examples(stop, {"goniocal rig stop --port /dev/ttyUSB0"});
  stop->callback([&exit_code, s] {
    open_rig(s->port)->stop();
    print({{"stopped", true}}, s->json, "stopped");
    exit_code = 0;
  });
}

void add_watch(CLI::App& rig, int& exit_code) {
  auto* sub = rig.add_subcommand("watch", "Print the rig's events (homed, settled, triggered, fault) as they arrive");
  auto c = add_common(*sub, "One JSON object per line: {event, ...}");
  auto count = std::make_shared<int>(0);
  auto seconds = std::make_shared<double>(0);
  sub->add_option("--count", *count, "Stop after this many events (0: never)")->capture_default_str()->check(CLI::NonNegativeNumber);
  sub->add_option("--duration-s", *seconds, "Stop after this long (0: never)")->capture_default_str()->check(non_negative());
  examples(sub, {"goniocal rig watch --port /dev/ttyUSB0", "goniocal rig watch --port /dev/ttyUSB0 --json --count 10"});
  sub->callback([&exit_code, c, count, seconds] {
    auto client = open_rig(c->port);
    const auto start = std::chrono::steady_clock::now();
    int seen = 0;
    exit_code = 0;
    while ((*count == 0 || seen < *count) &&
           (*seconds <= 0 || std::chrono::steady_clock::now() - start < std::chrono::duration<double>(*seconds))) {
      auto event = client->next_event(std::chrono::milliseconds(100));
      if (!event) continue;
      ++seen;
      if (c->json) {
        std::printf("%s\n", event_json(*event).dump().c_str());
      } else if (event->triggered) {
        std::printf("triggered %u at %s\n", event->triggered->trigger_count,
                    position_text(event->triggered->deg, event->triggered->counts).c_str());
      } else if (event->settled) {
        std::printf("settled at %s\n", position_text(event->settled->deg, event->settled->counts).c_str());
      } else if (event->fault) {
        std::printf("fault %s, axis %s, at %s\n", event->fault->name.c_str(), rig::axis_name(event->fault->axis).c_str(),
                    position_text(event->fault->deg, event->fault->counts).c_str());
      } else {
        std::printf("%s %s\n", event->type.c_str(), rig::axis_name(event->axis).c_str());
      }
      std::fflush(stdout);
    }
  });
}

}  // namespace

void add_rig_control_commands(CLI::App& app, int& exit_code) {
  CLI::App* rig = app.get_subcommand("rig");
  add_status(*rig, exit_code);
  add_home(*rig, exit_code);
  add_move(*rig, exit_code);
  add_trigger(*rig, exit_code);
  add_config(*rig, exit_code);
  add_clear_fault(*rig, exit_code);
  add_watch(*rig, exit_code);
  examples(rig->get_subcommand("config"), {"goniocal rig config list", "goniocal rig config get max_velocity_cps --axis psi --port /dev/ttyUSB0"});
  examples(rig, {"goniocal rig info --port /dev/ttyUSB0", "goniocal rig move --port /dev/ttyUSB0 --psi 5 --phi -3 --trigger"});

  auto* emulator = app.add_subcommand("emulator", "Run the rig firmware on a simulated table (see goniocal-emulator --help)");
  emulator->allow_extras();
  emulator->prefix_command();
  emulator->fallthrough(false);  // every word after "emulator" is the emulator's, not goniocal's
  emulator->set_help_flag();  // --help goes to the emulator's own usage
  emulator->callback([&exit_code, emulator] {
    std::vector<std::string> args = emulator->remaining();
    std::vector<char*> argv;
    static char program[] = "goniocal emulator";
    argv.push_back(program);
    for (std::string& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    exit_code = sim::emulator_main(static_cast<int>(argv.size() - 1), argv.data());
  });
}

}  // namespace goniocal::cli
