// The emulator's control language: fault injection and status, one command per line, from the
// control socket, --inject*, or Emulator::command() in another thread (queued for the run loop).
//   estop on|off; driver-fault AXIS on|off; stall AXIS on|off; encoder-dropout AXIS on|off;
//   exposure never|normal; link-drop P; link-corrupt P; link-duplicate P; disconnect MS;
//   disconnect-every SECONDS MS; reset [power-on|watchdog|pin|bootloader]; status; quit
// and the commands a program adds (Emulator::add_commands), tried first.
#include <cmath>
#include <cstdlib>
#include <sstream>

#include "emulator_impl.h"

extern "C" {
#include "rig/firmware.h"
}

namespace goniocal::sim {
namespace {

int parse_axis(const std::string& word) {
  if (word == "0" || word == "psi") return 0;
  if (word == "1" || word == "phi") return 1;
  return -1;
}

int parse_on_off(const std::string& word) {
  if (word == "on" || word == "1") return 1;
  if (word == "off" || word == "0") return 0;
  return -1;
}

bool parse_probability(const std::string& word, double& p) {
  char* end = nullptr;
  p = std::strtod(word.c_str(), &end);
  return !word.empty() && *end == '\0' && p >= 0 && p <= 1;
}

bool parse_non_negative(const std::string& word, double& v) {
  char* end = nullptr;
  v = std::strtod(word.c_str(), &end);
  return !word.empty() && *end == '\0' && v >= 0 && std::isfinite(v);
}

}  // namespace

std::string Emulator::Impl::status_json() const {
  char text[1024];
  std::snprintf(text, sizeof text,
                "{\"virtual_s\":%.6f,\"real_s\":%.3f,\"true_deg\":[%.9f,%.9f],\"from_index_deg\":[%.9f,%.9f],"
                "\"motor_steps\":[%lld,%lld],\"trigger_pulses\":%u,\"estop\":%s,\"busy\":%s,"
                "\"link_down\":%s,\"last_host_byte_virtual_s\":%.6f,\"last_host_command_virtual_s\":%.6f,"
                "\"last_step_virtual_s\":%.6f,"
                "\"fault_event_virtual_s\":%.6f,\"injected\":{",
                static_cast<double>(board.now) / SIM_TICK_HZ, real_seconds() - started_real,
                board.axis[0].angle_deg, board.axis[1].angle_deg,
                board.axis[0].angle_deg - board.axis[0].p.index_deg,
                board.axis[1].angle_deg - board.axis[1].p.index_deg,
                static_cast<long long>(board.axis[0].motor_steps),
                static_cast<long long>(board.axis[1].motor_steps), board.trigger_pulses,
                board.estop ? "true" : "false", rig_firmware_busy() ? "true" : "false",
                link_down() ? "true" : "false", static_cast<double>(last_rx_tick) / SIM_TICK_HZ,
                static_cast<double>(last_command_tick) / SIM_TICK_HZ,
                static_cast<double>(last_step_tick) / SIM_TICK_HZ, static_cast<double>(fault_event_tick) / SIM_TICK_HZ);
  std::map<std::string, uint64_t> all = injected;
  all.insert(faults.injected().begin(), faults.injected().end());
  std::string json = text;
  for (auto it = all.begin(); it != all.end(); ++it) {
    json += (it == all.begin() ? "\"" : ",\"") + it->first + "\":" + std::to_string(it->second);
  }
  return json + "}}";
}

std::string Emulator::Impl::execute(const std::string& line) {
  for (const auto& [usage, handler] : extra_commands) {
    if (auto reply = handler(line)) return *reply;
  }
  std::istringstream in(line);
  std::string verb, a, b;
  in >> verb >> a >> b;
  std::string usage = "error: unknown command '" + line +
      "' (estop on|off, driver-fault AXIS on|off, stall AXIS on|off, encoder-dropout AXIS "
      "on|off, exposure never|normal, link-drop P, link-corrupt P, link-duplicate P, disconnect MS, "
      "disconnect-every SECONDS MS, reset [power-on|watchdog|pin|bootloader], status, quit";
  for (const auto& extra : extra_commands) usage += ", " + extra.first;
  usage += ")";
  if (verb == "estop" && parse_on_off(a) >= 0) {
    if (parse_on_off(a) == 1 && !board.estop) injected["estop"]++;
    sim_board_set_estop(&board, parse_on_off(a) == 1);
  } else if ((verb == "driver-fault" || verb == "stall" || verb == "encoder-dropout") &&
             parse_axis(a) >= 0 && parse_on_off(b) >= 0) {
    const auto axis = static_cast<uint8_t>(parse_axis(a));
    const bool on = parse_on_off(b) == 1;
    if (on) injected[verb]++;
    if (verb == "driver-fault") sim_board_set_driver_fault(&board, axis, on);
    if (verb == "stall") board.axis[axis].stalled = on;
    if (verb == "encoder-dropout") board.axis[axis].encoder_dropout = on;
  } else if (verb == "exposure" && (a == "never" || a == "normal")) {
    if (a == "never" && !board.exposure_never) injected["exposure-never"]++;
    board.exposure_never = a == "never";
  } else if (verb == "link-drop" || verb == "link-corrupt" || verb == "link-duplicate") {
    double p = 0;
    if (!parse_probability(a, p)) return "error: " + verb + " needs a probability 0..1, got '" + a + "'";
    (verb == "link-drop" ? faults.drop : verb == "link-corrupt" ? faults.corrupt : faults.duplicate) = p;
  } else if (verb == "disconnect") {
    double ms = 0;
    if (!parse_non_negative(a, ms)) return "error: disconnect needs milliseconds, got '" + a + "'";
    faults.disconnect_for(ms, real_seconds());
  } else if (verb == "disconnect-every") {
    // The period and the outage are real (wall-clock) time, as the host's timeouts are.
    double period = 0, ms = 0;
    if (!parse_non_negative(a, period) || !parse_non_negative(b, ms) || (period > 0 && ms >= period * 1000.0)) {
      return "error: disconnect-every needs SECONDS (0 = off) and MS shorter than the period, got '" + a + "' '" +
             b + "'";
    }
    faults.disconnect_every(period, ms, real_seconds());
  } else if (verb == "reset" && a == "bootloader") {
    if (!chip) return "error: reset bootloader needs the emulator started with --flash FILE";
    chip->enter_bootloader();
  } else if (verb == "reset") {
    if (!a.empty() && a != "watchdog" && a != "pin" && a != "power-on") return usage;
    injected["reset"]++;
    reset(a == "watchdog" ? RIG_RESET_WATCHDOG : a == "pin" ? RIG_RESET_PIN : RIG_RESET_POWER_ON);
  } else if (verb == "status") {
    return "ok " + status_json();
  } else if (verb == "quit") {
    stopping = true;
  } else {
    return usage;
  }
  return "ok";
}

void Emulator::Impl::run_commands() {
  std::vector<std::pair<std::string, std::shared_ptr<std::promise<std::string>>>> now;
  {
    std::lock_guard<std::mutex> lock(queue_mutex);
    now.swap(queued);
  }
  for (auto& [line, reply] : now) reply->set_value(execute(line));
  while (!scheduled.empty() && scheduled.begin()->first <= board.now) {
    const std::string line = scheduled.begin()->second;
    scheduled.erase(scheduled.begin());
    run_scheduled(line);
  }
  while (!scheduled_real.empty() && scheduled_real.begin()->first <= real_seconds() - started_real) {
    const std::string line = scheduled_real.begin()->second;
    scheduled_real.erase(scheduled_real.begin());
    run_scheduled(line);
  }
}

// A timed injection says when it happened on both clocks: the virtual clock runs --speed
// times faster than the wall clock while the firmware is busy, so the two part quickly.
void Emulator::Impl::run_scheduled(const std::string& line) {
  const std::string reply = execute(line);
  std::fprintf(stderr, "goniocal-emulator: at %.3f s virtual, %.3f s wall: %s: %s\n",
               static_cast<double>(board.now) / SIM_TICK_HZ, real_seconds() - started_real, line.c_str(),
               reply.c_str());
}

std::string Emulator::command(const std::string& line) {
  if (!impl_->running || std::this_thread::get_id() == impl_->loop_thread) return impl_->execute(line);
  auto reply = std::make_shared<std::promise<std::string>>();
  std::future<std::string> answer = reply->get_future();
  {
    std::lock_guard<std::mutex> lock(impl_->queue_mutex);
    impl_->queued.emplace_back(line, reply);
  }
  // The loop takes commands every turn (at most a millisecond apart); a loop that has stopped
  // answers nothing.
  if (answer.wait_for(std::chrono::seconds(5)) != std::future_status::ready) return "error: the emulator is not running";
  return answer.get();
}

void Emulator::command_at(double virtual_seconds, const std::string& line) {
  impl_->scheduled.emplace(static_cast<uint64_t>(virtual_seconds * SIM_TICK_HZ), line);
}

void Emulator::command_after(double real_seconds, const std::string& line) {
  impl_->scheduled_real.emplace(real_seconds, line);
}

}  // namespace goniocal::sim
