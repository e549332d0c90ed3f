// The emulator's run loop: serial transports, paced virtual clock, ground truth, injection.
#include "emulator.h"
#include "flashed_chip.h"

#include <fcntl.h>
#include <poll.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <netinet/in.h>
#include <arpa/inet.h>
#include <termios.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <deque>
#include <map>
#include <future>
#include <mutex>
#include <random>
#include <sstream>
#include <stdexcept>
#include <thread>

extern "C" {
#include "goniocal/protocol/messages.h"
#include "goniocal/protocol/wire.h"
#include "rig/firmware.h"
}

namespace goniocal::sim {

namespace {

constexpr uint32_t kPollEveryTicks = 100;        // the firmware's main loop: every 100 us
constexpr uint64_t kMaxChunkTicks = 2000;        // virtual time per loop turn, at most
constexpr uint64_t kTicksPerStepTick = SIM_TICK_HZ / SIM_STEP_TICK_HZ;
// Bytes from the host reach the firmware's 512-byte receive ring at most this many between two
// of its polls (the poll empties the ring), so no write of any size overruns it (SPEC.md 5.3).
constexpr size_t kUartBytesPerPoll = 256;
constexpr size_t kUartQueueLimit = 65536;  // beyond this the pty/socket is left unread: backpressure

double real_seconds() {
  using clock = std::chrono::steady_clock;
  return std::chrono::duration<double>(clock::now().time_since_epoch()).count();
}

void set_nonblocking(int fd) { fcntl(fd, F_SETFL, fcntl(fd, F_GETFL) | O_NONBLOCK); }

void check(bool ok, const std::string& what) {
  if (!ok) throw std::runtime_error(what + ": " + std::strerror(errno));
}

sim_board* g_board = nullptr;  // the one board the firmware's ISR hooks belong to

}  // namespace

struct Emulator::Impl {
  EmulatorOptions options;
  sim_board board{};
  std::string pty_name;
  int pty_master = -1, pty_slave = -1;
  int tcp_listen = -1, tcp_client = -1, bound_port = -1;
  int control_listen = -1;
  std::vector<int> control_clients;
  std::map<int, std::string> control_buffers;
  FILE* ground_truth = nullptr;
  std::vector<TriggerHook> hooks;
  std::atomic<bool> stopping{false};
  std::atomic<bool> running{false};
  std::mutex queue_mutex;
  // Commands from other threads, each with the promise of its reply.
  std::vector<std::pair<std::string, std::shared_ptr<std::promise<std::string>>>> queued;
  std::thread::id loop_thread;
  std::multimap<uint64_t, std::string> scheduled;   // virtual tick -> command
  std::multimap<double, std::string> scheduled_real;  // real seconds since start -> command
  std::mt19937_64 rng;
  double drop_probability = 0, corrupt_probability = 0, duplicate_probability = 0;
  double disconnected_until = 0;  // real seconds
  // disconnect-every: the cable is pulled for periodic_ms every periodic_s (real seconds).
  double periodic_s = 0, periodic_ms = 0, next_periodic = 0;
  const double started_real = real_seconds();
  // What was injected, by kind, for the `status` command: a soak reports "faults injected".
  std::map<std::string, uint64_t> injected;
  // The frame under way in each direction (bytes after the last 0x00), for link-duplicate.
  std::vector<uint8_t> frame_to_host, frame_to_firmware;
  std::deque<uint8_t> uart_rx;  // host bytes on their way into the firmware's receive ring
  uint64_t last_rx_tick = 0;    // virtual time the firmware last heard a byte from the host
  uint64_t last_command_tick = 0;  // ... and a whole command (a reliable frame: what feeds its heartbeat)
  gp_decoder host_frames{};
  uint64_t last_step_tick = 0;  // virtual time either motor last took a step
  // The firmware's FAULT events as they leave the MCU (before any injected damage): when the
  // alarm was raised, in virtual time, for measuring reaction times.
  gp_decoder mcu_frames{};
  uint64_t fault_event_tick = 0;
  int fault_event_seq = -1;
  std::atomic<uint64_t> now_ticks{0};
  std::unique_ptr<FlashedChip> chip;  // with options.flash_path: the ROM bootloader and flash
  bool halted = false;                // GO found nothing bootable: the MCU hangs, silent
  std::string flashed_version, flashed_build;

  bool firmware_running() const { return !halted && !(chip && chip->in_bootloader()); }

  // A reset that runs the flash: the image's record names the firmware IDENTIFY reports.
  void boot_from_flash(rig_reset_cause cause) {
    const auto fw = chip->boot();
    if (!fw) {
      halted = true;
      std::fprintf(stderr, "goniocal-emulator: the flash holds %s: the MCU does not run it "
                   "(enter the bootloader with the control command 'reset bootloader')\n",
                   chip->problem().c_str());
      return;
    }
    halted = false;
    if (!fw->version.empty()) {
      flashed_version = fw->version;
      flashed_build = fw->build_id;
      board.info.firmware_version = flashed_version.c_str();
      board.info.build_id = flashed_build.c_str();
      if (chip->booted_board()) board.info.board = chip->booted_board();
    }
    board.reset_cause = cause;
    uart_rx.clear();  // a reset MCU's receive ring starts empty
    rig_firmware_init(&board.port);
  }

  bool link_down() const { return real_seconds() < disconnected_until; }

  bool chance(double p) { return p > 0 && std::uniform_real_distribution<double>(0, 1)(rng) < p; }

  // The cable is out for `ms` from now ("disconnect 0" plugs it back in).
  void disconnect_for(double ms) {
    disconnected_until = real_seconds() + ms / 1000.0;
    if (ms > 0) injected["disconnects"]++;
  }

  // Applies the injected link faults to bytes in either direction; false = byte lost.
  bool mangle(uint8_t& byte) {
    if (chance(drop_probability)) {
      injected["bytes_dropped"]++;
      return false;
    }
    if (chance(corrupt_probability)) {
      byte = static_cast<uint8_t>(byte ^ (1u << (rng() % 8)));
      injected["bytes_corrupted"]++;
    }
    return true;
  }

  // Passes `byte` on through `deliver`; at the end of a frame (its closing 0x00), with
  // probability duplicate_probability, delivers the whole frame once more ("00 COBS 00").
  template <typename Deliver>
  void pass_on(uint8_t byte, std::vector<uint8_t>& frame, Deliver&& deliver) {
    deliver(byte);
    if (byte != 0) {
      frame.push_back(byte);
      return;
    }
    if (!frame.empty() && chance(duplicate_probability)) {
      injected["frames_duplicated"]++;
      deliver(0);
      for (uint8_t b : frame) deliver(b);
      deliver(0);
    }
    frame.clear();
  }

  size_t serial_out(const uint8_t* data, size_t len) {
    // Note a FAULT event's first transmission (not its retransmissions).
    for (size_t i = 0; i < len; ++i) {
      gp_frame frame;
      gp_frame_error error;
      if (gp_decoder_feed(&mcu_frames, data[i], &frame, &error) == GP_DECODE_FRAME &&
          frame.header.type == GP_MSG_EVENT_FAULT && frame.header.seq != fault_event_seq) {
        fault_event_seq = frame.header.seq;
        fault_event_tick = board.now;
      }
    }
    if (link_down()) return len;  // the cable is out: the bytes go nowhere
    std::vector<uint8_t> out;
    out.reserve(len);
    const std::vector<uint8_t> frame_before = frame_to_host;
    for (size_t i = 0; i < len; ++i) {
      uint8_t byte = data[i];
      if (mangle(byte)) pass_on(byte, frame_to_host, [&out](uint8_t b) { out.push_back(b); });
    }
    size_t accepted = len;
    if (pty_master >= 0 && !out.empty()) {
      // A full pty (nobody reading) takes nothing: the firmware keeps the bytes and offers
      // them again. A partial write loses the tail, as a UART overrun would.
      const ssize_t n = ::write(pty_master, out.data(), out.size());
      if (n < 0 && (errno == EAGAIN || errno == EWOULDBLOCK)) {
        accepted = 0;
        frame_to_host = frame_before;
      }
    }
    if (tcp_client >= 0 && !out.empty()) {
      ssize_t n = ::send(tcp_client, out.data(), out.size(), MSG_NOSIGNAL | MSG_DONTWAIT);
      if (n < 0 && errno != EAGAIN && errno != EWOULDBLOCK) {
        ::close(tcp_client);
        tcp_client = -1;
      }
    }
    return accepted;
  }

  void on_trigger(const sim_trigger_info& info) {
    TriggerEvent event{};
    event.info = info;
    for (uint8_t axis = 0; axis < RIG_AXIS_COUNT; ++axis) {
      event.from_index_deg[axis] = info.true_deg[axis] - board.axis[axis].p.index_deg;
    }
    if (ground_truth != nullptr) {
      const double cpr[2] = {board.axis[0].p.counts_per_rev, board.axis[1].p.counts_per_rev};
      std::fprintf(ground_truth, "%u,%llu,%.9f,%.9f,%.9f,%.9f,%.3f,%.3f,%d,%d\n", info.pulse,
                   static_cast<unsigned long long>(info.tick), info.true_deg[0], info.true_deg[1],
                   event.from_index_deg[0], event.from_index_deg[1],
                   event.from_index_deg[0] / 360.0 * cpr[0], event.from_index_deg[1] / 360.0 * cpr[1],
                   info.raw_count[0], info.raw_count[1]);
      std::fflush(ground_truth);
    }
    for (const TriggerHook& hook : hooks) hook(event);
  }

  void open_pty() {
    pty_master = posix_openpt(O_RDWR | O_NOCTTY);
    check(pty_master >= 0, "posix_openpt");
    check(grantpt(pty_master) == 0 && unlockpt(pty_master) == 0, "grantpt/unlockpt");
    pty_name = ptsname(pty_master);
    // Hold the slave open ourselves: the pty then survives hosts that come and go, and raw
    // mode set here (no echo, no line discipline) stays in force for the next opener.
    pty_slave = ::open(pty_name.c_str(), O_RDWR | O_NOCTTY);
    check(pty_slave >= 0, "open " + pty_name);
    termios tio{};
    tcgetattr(pty_slave, &tio);
    cfmakeraw(&tio);
    tcsetattr(pty_slave, TCSANOW, &tio);
    set_nonblocking(pty_master);
  }

  void open_tcp(int port) {
    tcp_listen = ::socket(AF_INET, SOCK_STREAM, 0);
    check(tcp_listen >= 0, "socket");
    int one = 1;
    setsockopt(tcp_listen, SOL_SOCKET, SO_REUSEADDR, &one, sizeof one);
    sockaddr_in addr{};
    addr.sin_family = AF_INET;
    addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    addr.sin_port = htons(static_cast<uint16_t>(port));
    check(::bind(tcp_listen, reinterpret_cast<sockaddr*>(&addr), sizeof addr) == 0,
          "bind 127.0.0.1:" + std::to_string(port));
    check(::listen(tcp_listen, 1) == 0, "listen");
    socklen_t len = sizeof addr;
    getsockname(tcp_listen, reinterpret_cast<sockaddr*>(&addr), &len);
    bound_port = ntohs(addr.sin_port);
    set_nonblocking(tcp_listen);
  }

  void open_control(const std::string& path) {
    control_listen = ::socket(AF_UNIX, SOCK_STREAM, 0);
    check(control_listen >= 0, "socket");
    sockaddr_un addr{};
    addr.sun_family = AF_UNIX;
    if (path.size() >= sizeof addr.sun_path) throw std::runtime_error("control path too long: " + path);
    std::strncpy(addr.sun_path, path.c_str(), sizeof addr.sun_path - 1);
    ::unlink(path.c_str());
    check(::bind(control_listen, reinterpret_cast<sockaddr*>(&addr), sizeof addr) == 0, "bind " + path);
    check(::listen(control_listen, 4) == 0, "listen " + path);
    set_nonblocking(control_listen);
  }

  void feed_firmware(const uint8_t* data, size_t len) {
    if (link_down()) return;
    if (chip && chip->in_bootloader()) {
      std::vector<uint8_t> bytes;
      for (size_t i = 0; i < len; ++i) {
        uint8_t byte = data[i];
        if (mangle(byte)) bytes.push_back(byte);
      }
      if (chip->receive(bytes.data(), bytes.size())) boot_from_flash(RIG_RESET_SOFTWARE);
      return;
    }
    if (halted) return;  // a hung MCU hears nothing
    last_rx_tick = board.now;
    for (size_t i = 0; i < len; ++i) {
      uint8_t byte = data[i];
      if (mangle(byte)) {
        pass_on(byte, frame_to_firmware, [this](uint8_t b) {
          gp_frame frame;
          gp_frame_error error;
          if (gp_decoder_feed(&host_frames, b, &frame, &error) == GP_DECODE_FRAME &&
              (frame.header.flags & GP_FLAG_RELIABLE)) {
            last_command_tick = board.now;
          }
          uart_rx.push_back(b);
        });
      }
    }
  }

  void service_io() {
    uint8_t buf[512];
    if (pty_master >= 0) {
      while (uart_rx.size() < kUartQueueLimit) {
        ssize_t n = ::read(pty_master, buf, sizeof buf);
        if (n <= 0) break;
        feed_firmware(buf, static_cast<size_t>(n));
      }
    }
    if (tcp_listen >= 0 && tcp_client < 0) {
      tcp_client = ::accept(tcp_listen, nullptr, nullptr);
      if (tcp_client >= 0) set_nonblocking(tcp_client);
    }
    if (tcp_client >= 0) {
      while (uart_rx.size() < kUartQueueLimit) {
        ssize_t n = ::recv(tcp_client, buf, sizeof buf, 0);
        if (n == 0 || (n < 0 && errno != EAGAIN && errno != EWOULDBLOCK)) {
          ::close(tcp_client);
          tcp_client = -1;
          break;
        }
        if (n < 0) break;
        feed_firmware(buf, static_cast<size_t>(n));
      }
    }
    service_control();
  }

  void service_control() {
    if (control_listen < 0) return;
    for (int fd; (fd = ::accept(control_listen, nullptr, nullptr)) >= 0;) {
      set_nonblocking(fd);
      control_clients.push_back(fd);
    }
    for (size_t i = 0; i < control_clients.size();) {
      const int fd = control_clients[i];
      char buf[256];
      ssize_t n = ::recv(fd, buf, sizeof buf, 0);
      if (n == 0 || (n < 0 && errno != EAGAIN && errno != EWOULDBLOCK)) {
        ::close(fd);
        control_buffers.erase(fd);
        control_clients.erase(control_clients.begin() + static_cast<long>(i));
        continue;
      }
      if (n > 0) {
        std::string& pending = control_buffers[fd];
        pending.append(buf, static_cast<size_t>(n));
        for (size_t eol; (eol = pending.find('\n')) != std::string::npos;) {
          std::string reply = execute(pending.substr(0, eol)) + "\n";
          pending.erase(0, eol + 1);
          (void)::send(fd, reply.data(), reply.size(), MSG_NOSIGNAL);
        }
      }
      ++i;
    }
  }

  static int parse_axis(const std::string& word) {
    if (word == "0" || word == "psi") return 0;
    if (word == "1" || word == "phi") return 1;
    return -1;
  }

  static int parse_on_off(const std::string& word) {
    if (word == "on" || word == "1") return 1;
    if (word == "off" || word == "0") return 0;
    return -1;
  }

  std::string status_json() const {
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
    std::string json = text;
    for (auto it = injected.begin(); it != injected.end(); ++it) {
      json += (it == injected.begin() ? "\"" : ",\"") + it->first + "\":" + std::to_string(it->second);
    }
    return json + "}}";
  }

  static bool parse_probability(const std::string& word, double& p) {
    char* end = nullptr;
    p = std::strtod(word.c_str(), &end);
    return !word.empty() && *end == '\0' && p >= 0 && p <= 1;
  }

  static bool parse_non_negative(const std::string& word, double& v) {
    char* end = nullptr;
    v = std::strtod(word.c_str(), &end);
    return !word.empty() && *end == '\0' && v >= 0 && std::isfinite(v);
  }

  std::string execute(const std::string& line) {
    std::istringstream in(line);
    std::string verb, a, b;
    in >> verb >> a >> b;
    const std::string usage = "error: unknown command '" + line +
        "' (estop on|off, driver-fault AXIS on|off, stall AXIS on|off, encoder-dropout AXIS "
        "on|off, exposure never|normal, link-drop P, link-corrupt P, link-duplicate P, disconnect MS, "
        "disconnect-every SECONDS MS, reset [power-on|watchdog|pin|bootloader], status, quit)";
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
      (verb == "link-drop" ? drop_probability : verb == "link-corrupt" ? corrupt_probability : duplicate_probability) = p;
    } else if (verb == "disconnect") {
      double ms = 0;
      if (!parse_non_negative(a, ms)) return "error: disconnect needs milliseconds, got '" + a + "'";
      disconnect_for(ms);
    } else if (verb == "disconnect-every") {
      // The period and the outage are real (wall-clock) time, as the host's timeouts are.
      double period = 0, ms = 0;
      if (!parse_non_negative(a, period) || !parse_non_negative(b, ms) || (period > 0 && ms >= period * 1000.0)) {
        return "error: disconnect-every needs SECONDS (0 = off) and MS shorter than the period, got '" + a + "' '" +
               b + "'";
      }
      periodic_s = period;
      periodic_ms = ms;
      next_periodic = real_seconds() + period;
    } else if (verb == "reset" && a == "bootloader") {
      if (!chip) return "error: reset bootloader needs the emulator started with --flash FILE";
      chip->enter_bootloader();
    } else if (verb == "reset") {
      const rig_reset_cause cause = a == "watchdog" ? RIG_RESET_WATCHDOG
                                    : a == "pin"    ? RIG_RESET_PIN
                                                    : RIG_RESET_POWER_ON;
      if (!a.empty() && a != "watchdog" && a != "pin" && a != "power-on") return usage;
      injected["reset"]++;
      if (chip) {
        boot_from_flash(cause);
      } else {
        board.reset_cause = cause;
        uart_rx.clear();
        rig_firmware_init(&board.port);
      }
    } else if (verb == "status") {
      return "ok " + status_json();
    } else if (verb == "quit") {
      stopping = true;
    } else {
      return usage;
    }
    return "ok";
  }

  void run_commands() {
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
  void run_scheduled(const std::string& line) {
    const std::string reply = execute(line);
    std::fprintf(stderr, "goniocal-emulator: at %.3f s virtual, %.3f s wall: %s: %s\n",
                 static_cast<double>(board.now) / SIM_TICK_HZ, real_seconds() - started_real, line.c_str(),
                 reply.c_str());
  }

  void advance(uint64_t ticks) {
    if (periodic_s > 0 && real_seconds() >= next_periodic) {
      disconnect_for(periodic_ms);
      next_periodic += periodic_s;
    }
    for (uint64_t t = 0; t < ticks; t += kTicksPerStepTick) {
      const int64_t steps = board.axis[0].motor_steps + board.axis[1].motor_steps;
      sim_board_tick(&board);
      if (board.axis[0].motor_steps + board.axis[1].motor_steps != steps) last_step_tick = board.now;
      if (board.now % kPollEveryTicks == 0 && firmware_running()) {
        for (size_t i = 0; i < kUartBytesPerPoll && !uart_rx.empty(); ++i) {
          rig_isr_serial_rx(uart_rx.front());
          uart_rx.pop_front();
        }
        rig_firmware_poll();
      }
    }
    now_ticks = board.now;
  }

  void loop() {
    loop_thread = std::this_thread::get_id();
    running = true;
    bool was_busy = false;
    double anchor_real = real_seconds();
    uint64_t anchor_virtual = board.now;
    while (!stopping) {
      service_io();
      run_commands();
      const bool busy = rig_firmware_busy();
      const double now_real = real_seconds();
      if (busy != was_busy) {  // re-anchor when the pace changes
        was_busy = busy;
        anchor_real = now_real;
        anchor_virtual = board.now;
      }
      const double rate = busy ? options.speed : 1.0;
      uint64_t target;
      if (rate <= 0.0) {
        target = board.now + kMaxChunkTicks;
      } else {
        target = anchor_virtual + static_cast<uint64_t>(rate * (now_real - anchor_real) * SIM_TICK_HZ);
      }
      if (target > board.now) {
        const uint64_t chunk = std::min<uint64_t>(target - board.now, kMaxChunkTicks);
        advance(chunk - chunk % kTicksPerStepTick + kTicksPerStepTick);
      } else {
        // Ahead of the pace: sleep until bytes arrive or a millisecond passes.
        std::vector<pollfd> fds;
        for (int fd : {pty_master, tcp_client, tcp_listen, control_listen}) {
          if (fd >= 0) fds.push_back({fd, POLLIN, 0});
        }
        for (int fd : control_clients) fds.push_back({fd, POLLIN, 0});
        (void)::poll(fds.data(), fds.size(), 1);
      }
    }
    running = false;
  }
};

Emulator::Emulator(const EmulatorOptions& options) : impl_(std::make_unique<Impl>()) {
  if (g_board != nullptr) throw std::runtime_error("only one Emulator per process");
  Impl& m = *impl_;
  m.options = options;
  m.rng.seed(options.seed);
  gp_decoder_init(&m.mcu_frames);
  gp_decoder_init(&m.host_frames);
  sim_board_init(&m.board, options.axes);
  g_board = &m.board;
  m.board.exposure_delay_us = options.exposure_delay_us;
  m.board.exposure_us = options.exposure_us;
  m.board.reset_cause = options.reset_cause;
  m.board.serial_user = &m;
  m.board.serial_out = [](void* user, const uint8_t* data, size_t len) {
    return static_cast<Impl*>(user)->serial_out(data, len);
  };
  sim_core_hooks hooks{};
  hooks.step_tick = [](void*) { rig_isr_step_tick(); };
  hooks.index = [](void*, uint8_t axis, int32_t count) { rig_isr_encoder_index(axis, count); };
  hooks.trigger_edge = [](void*, uint32_t tick, int32_t a, int32_t b) { rig_isr_trigger_edge(tick, a, b); };
  hooks.exposure_edge = [](void*, uint32_t tick, bool active) { rig_isr_exposure_edge(tick, active); };
  hooks.safety_input = [](void*) { rig_isr_safety_input(); };
  sim_board_set_hooks(&m.board, &hooks);
  sim_board_add_trigger_hook(
      &m.board, [](void* user, const sim_trigger_info* info) { static_cast<Impl*>(user)->on_trigger(*info); },
      &m);
  if (!options.ground_truth_path.empty()) {
    m.ground_truth = std::fopen(options.ground_truth_path.c_str(), "w");
    if (m.ground_truth == nullptr) {
      throw std::runtime_error("cannot write ground truth " + options.ground_truth_path + ": " +
                               std::strerror(errno));
    }
    std::fprintf(m.ground_truth,
                 "pulse,tick_us,psi_true_deg,phi_true_deg,psi_from_index_deg,phi_from_index_deg,"
                 "psi_from_index_counts,phi_from_index_counts,psi_raw_count,phi_raw_count\n");
    std::fflush(m.ground_truth);
  }
  if (options.open_pty) m.open_pty();
  if (options.tcp_port >= 0) m.open_tcp(options.tcp_port);
  if (!options.control_path.empty()) m.open_control(options.control_path);
  if (!options.flash_path.empty()) {
    m.chip = std::make_unique<FlashedChip>(options.flash_path,
                                           [&m](const uint8_t* bytes, size_t length) { m.serial_out(bytes, length); });
    m.board.port.enter_bootloader = [](void* ctx) {
      static_cast<Impl*>(static_cast<sim_board*>(ctx)->serial_user)->chip->enter_bootloader();
    };
    if (options.start_in_bootloader) m.chip->enter_bootloader();
    m.boot_from_flash(options.reset_cause);
  } else {
    rig_firmware_init(&m.board.port);
  }
}

Emulator::~Emulator() {
  Impl& m = *impl_;
  for (int fd : {m.pty_master, m.pty_slave, m.tcp_listen, m.tcp_client, m.control_listen}) {
    if (fd >= 0) ::close(fd);
  }
  for (int fd : m.control_clients) ::close(fd);
  if (!m.options.control_path.empty()) ::unlink(m.options.control_path.c_str());
  if (m.ground_truth != nullptr) std::fclose(m.ground_truth);
  g_board = nullptr;
}

const std::string& Emulator::pty_path() const { return impl_->pty_name; }
int Emulator::tcp_port() const { return impl_->bound_port; }
void Emulator::add_trigger_hook(TriggerHook hook) { impl_->hooks.push_back(std::move(hook)); }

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

void Emulator::run() { impl_->loop(); }
void Emulator::stop() { impl_->stopping = true; }
uint64_t Emulator::virtual_ticks() const { return impl_->now_ticks; }

}  // namespace goniocal::sim
