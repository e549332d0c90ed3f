// The emulator's run loop: the serial byte path through the link faults, the flash, the ground
// truth and the paced virtual clock. The control language is in emulator_control.cpp.
#include "emulator_impl.h"

#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstring>
#include <stdexcept>

extern "C" {
#include "goniocal/protocol/messages.h"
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

sim_board* g_board = nullptr;  // the one board the firmware's ISR hooks belong to

}  // namespace

double real_seconds() {
  using clock = std::chrono::steady_clock;
  return std::chrono::duration<double>(clock::now().time_since_epoch()).count();
}

// A reset that runs the flash: the image's record names the firmware IDENTIFY reports.
void Emulator::Impl::boot_from_flash(rig_reset_cause cause) {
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

void Emulator::Impl::reset(rig_reset_cause cause) {
  if (chip) {
    boot_from_flash(cause);
  } else {
    board.reset_cause = cause;
    uart_rx.clear();
    rig_firmware_init(&board.port);
  }
}

size_t Emulator::Impl::serial_out(const uint8_t* data, size_t len) {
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
  const std::vector<uint8_t> frame_before = to_host.frame;
  for (size_t i = 0; i < len; ++i) faults.carry(to_host, data[i], [&out](uint8_t b) { out.push_back(b); });
  size_t accepted = len;
  if (pty.master >= 0 && !out.empty()) {
    // A full pty (nobody reading) takes nothing: the firmware keeps the bytes and offers
    // them again. A partial write loses the tail, as a UART overrun would.
    const ssize_t n = ::write(pty.master, out.data(), out.size());
    if (n < 0 && (errno == EAGAIN || errno == EWOULDBLOCK)) {
      accepted = 0;
      to_host.frame = frame_before;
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

void Emulator::Impl::feed_firmware(const uint8_t* data, size_t len) {
  if (link_down()) return;
  if (chip && chip->in_bootloader()) {
    std::vector<uint8_t> bytes;
    for (size_t i = 0; i < len; ++i) {
      uint8_t byte = data[i];
      if (faults.mangle(byte)) bytes.push_back(byte);
    }
    if (chip->receive(bytes.data(), bytes.size())) boot_from_flash(RIG_RESET_SOFTWARE);
    return;
  }
  if (halted) return;  // a hung MCU hears nothing
  last_rx_tick = board.now;
  for (size_t i = 0; i < len; ++i) {
    faults.carry(to_firmware, data[i], [this](uint8_t b) {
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

void Emulator::Impl::on_trigger(const sim_trigger_info& info) {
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

void Emulator::Impl::service_io() {
  uint8_t buf[512];
  if (pty.master >= 0) {
    while (uart_rx.size() < kUartQueueLimit) {
      ssize_t n = ::read(pty.master, buf, sizeof buf);
      if (n <= 0) break;
      feed_firmware(buf, static_cast<size_t>(n));
    }
  }
  if (tcp_listen >= 0 && tcp_client < 0) {
    tcp_client = ::accept4(tcp_listen, nullptr, nullptr, SOCK_NONBLOCK | SOCK_CLOEXEC);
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
  if (control) control->service([this](const std::string& line) { return execute(line); });
}

void Emulator::Impl::advance(uint64_t ticks) {
  faults.poll(real_seconds());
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

// The virtual clock follows the wall clock while the firmware idles and runs options.speed times
// faster while it is busy (0: as fast as the CPU allows).
void Emulator::Impl::loop() {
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
      for (int fd : {pty.master, tcp_client, tcp_listen}) {
        if (fd >= 0) fds.push_back({fd, POLLIN, 0});
      }
      if (control) control->add_poll_fds(fds);
      (void)::poll(fds.data(), fds.size(), 1);
    }
  }
  running = false;
}

Emulator::Emulator(const EmulatorOptions& options) : impl_(std::make_unique<Impl>(options)) {
  if (g_board != nullptr) throw std::runtime_error("only one Emulator per process");
  Impl& m = *impl_;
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
  try {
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
    if (options.open_pty) m.pty = open_raw_pty();
    if (options.tcp_port >= 0) m.tcp_listen = listen_tcp_loopback(options.tcp_port, m.bound_port);
    if (!options.control_path.empty()) m.control = std::make_unique<ControlServer>(options.control_path);
    if (!options.flash_path.empty()) {
      m.chip = std::make_unique<FlashedChip>(
          options.flash_path, [&m](const uint8_t* bytes, size_t length) { m.serial_out(bytes, length); });
      m.board.port.enter_bootloader = [](void* ctx) {
        static_cast<Impl*>(static_cast<sim_board*>(ctx)->serial_user)->chip->enter_bootloader();
      };
      if (options.start_in_bootloader) m.chip->enter_bootloader();
      m.boot_from_flash(options.reset_cause);
    } else {
      rig_firmware_init(&m.board.port);
    }
  } catch (...) {
    m.close();  // what was opened is closed, and the next Emulator may be made
    throw;
  }
}

Emulator::~Emulator() { impl_->close(); }

void Emulator::Impl::close() {
  close_pty(pty);
  for (int* fd : {&tcp_listen, &tcp_client}) {
    if (*fd >= 0) ::close(*fd);
    *fd = -1;
  }
  control.reset();
  if (ground_truth != nullptr) std::fclose(ground_truth);
  ground_truth = nullptr;
  g_board = nullptr;
}

const std::string& Emulator::pty_path() const { return impl_->pty.path; }
int Emulator::tcp_port() const { return impl_->bound_port; }
void Emulator::add_trigger_hook(TriggerHook hook) { impl_->hooks.push_back(std::move(hook)); }
void Emulator::add_commands(const std::string& usage, CommandHandler handler) {
  impl_->extra_commands.emplace_back(usage, std::move(handler));
}

void Emulator::run() { impl_->loop(); }
void Emulator::stop() { impl_->stopping = true; }
uint64_t Emulator::virtual_ticks() const { return impl_->now_ticks; }

}  // namespace goniocal::sim
