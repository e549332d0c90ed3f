// goniocal_loopback_peer: a small stand-in rig on a pseudo-terminal, built on the same protocol
// library as the firmware. It answers every command (motion completes after --move-ms), keeps
// counters that show whether a command ran twice, and can misbehave on purpose:
//   --drop P / --corrupt P   lose / flip bytes in both directions with probability P
//   --protocol-major N       announce protocol version N in IDENTIFY
//   --header-version N       send frames whose header carries version N
//   --garbage                answer every input with random bytes instead of the protocol
//   --silent                 read everything, answer nothing
//   --vanish-after-ms T --return-after-ms U   close the pty at T, offer a new one U ms later
//   --tcp PORT               serve 127.0.0.1:PORT (0: any free port) instead of a pty
// It prints "PTY <path>" (or "TCP 127.0.0.1:<port>") once ready, and keeps --link PATH
// pointing at the current pty.
#include <arpa/inet.h>
#include <fcntl.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <poll.h>
#include <sys/socket.h>
#include <csignal>
#include <termios.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <random>
#include <string>
#include <vector>

#include "goniocal/protocol/link.h"
#include "goniocal/protocol/messages.h"

namespace {

volatile sig_atomic_t stop_requested = 0;
void on_signal(int) { stop_requested = 1; }

struct Options {
  double drop = 0, corrupt = 0;
  unsigned seed = 1;
  int protocol_major = GP_PROTOCOL_VERSION_MAJOR;
  int header_version = GP_PROTOCOL_VERSION_MAJOR;
  bool garbage = false, silent = false;
  std::string link_path;
  long vanish_after_ms = -1, return_after_ms = 500, exit_after_ms = 300000, move_ms = 20;
  int tcp_port = -1;  // >= 0: serve TCP on 127.0.0.1 instead of a pty (0 = any free port)
};

struct Pty {
  int master = -1;
  int slave = -1;  // held open so the master never sees a hang-up between host sessions
  std::string path;
};

Pty open_pty_pair(const std::string& link_path) {
  Pty p;
  p.master = posix_openpt(O_RDWR | O_NOCTTY);
  if (p.master < 0 || grantpt(p.master) != 0 || unlockpt(p.master) != 0) {
    std::perror("goniocal_loopback_peer: posix_openpt");
    std::exit(1);
  }
  p.path = ptsname(p.master);
  p.slave = ::open(p.path.c_str(), O_RDWR | O_NOCTTY);
  termios tio{};
  tcgetattr(p.slave, &tio);
  cfmakeraw(&tio);
  tcsetattr(p.slave, TCSANOW, &tio);
  fcntl(p.master, F_SETFL, O_NONBLOCK);
  if (!link_path.empty()) {
    std::string tmp = link_path + ".new";
    ::unlink(tmp.c_str());
    if (::symlink(p.path.c_str(), tmp.c_str()) != 0 || ::rename(tmp.c_str(), link_path.c_str()) != 0) {
      std::perror("goniocal_loopback_peer: symlink");
      std::exit(1);
    }
  }
  return p;
}

void close_pty(Pty& p, const std::string& link_path) {
  if (!link_path.empty()) ::unlink(link_path.c_str());
  ::close(p.slave);
  ::close(p.master);
  p = Pty{};
}

struct Motion {
  bool active = false;
  uint32_t done_at = 0;
  uint8_t axes = 0;
  bool trigger = false;
  bool homing = false;
};

class Peer {
 public:
  explicit Peer(const Options& o) : options_(o), rng_(o.seed) {
    gp_link_config config{};
    config.tx = [](void* user, const uint8_t* b, size_t n) { static_cast<Peer*>(user)->transmit(b, n); };
    config.deliver = [](void* user, uint8_t type, uint8_t seq, const uint8_t* p, size_t n) {
      static_cast<Peer*>(user)->execute(type, seq, p, n);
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
    std::uniform_real_distribution<double> u(0, 1);
    size_t w = 0;
    for (size_t i = 0; i < n; ++i) {
      if (options_.drop > 0 && u(rng_) < options_.drop) continue;
      uint8_t b = bytes[i];
      if (options_.corrupt > 0 && u(rng_) < options_.corrupt) b = static_cast<uint8_t>(b ^ (1u + rng_() % 255u));
      bytes[w++] = b;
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
    id.protocol_minor = GP_PROTOCOL_VERSION_MINOR;
    id.axis_count = GP_AXIS_COUNT;
    id.capabilities = GP_CAP_HARDWARE_TRIGGER | GP_CAP_INDEX_HOMING | GP_CAP_EMULATED;
    id.message_table_hash = gp_message_table_hash();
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

  Options options_;
  std::mt19937 rng_;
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

[[noreturn]] void usage(const char* why) {
  std::fprintf(stderr,
               "goniocal_loopback_peer: %s\nusage: goniocal_loopback_peer [--link PATH] [--drop P] [--corrupt P] "
               "[--seed N] [--protocol-major N] [--header-version N] [--garbage] [--silent] [--move-ms MS] "
               "[--vanish-after-ms MS] [--return-after-ms MS] [--exit-after-ms MS] [--tcp PORT]\n",
               why);
  std::exit(2);
}

Options parse(int argc, char** argv) {
  Options o;
  for (int i = 1; i < argc; ++i) {
    std::string a = argv[i];
    auto value = [&]() -> std::string {
      if (i + 1 >= argc) usage(("missing value after " + a).c_str());
      return argv[++i];
    };
    if (a == "--link") o.link_path = value();
    else if (a == "--drop") o.drop = std::stod(value());
    else if (a == "--corrupt") o.corrupt = std::stod(value());
    else if (a == "--seed") o.seed = static_cast<unsigned>(std::stoul(value()));
    else if (a == "--protocol-major") o.protocol_major = std::stoi(value());
    else if (a == "--header-version") o.header_version = std::stoi(value());
    else if (a == "--garbage") o.garbage = true;
    else if (a == "--silent") o.silent = true;
    else if (a == "--move-ms") o.move_ms = std::stol(value());
    else if (a == "--vanish-after-ms") o.vanish_after_ms = std::stol(value());
    else if (a == "--return-after-ms") o.return_after_ms = std::stol(value());
    else if (a == "--exit-after-ms") o.exit_after_ms = std::stol(value());
    else if (a == "--tcp") o.tcp_port = std::stoi(value());
    else usage(("unknown option " + a).c_str());
  }
  if (o.vanish_after_ms >= 0 && o.link_path.empty()) usage("--vanish-after-ms needs --link");
  if (o.tcp_port >= 0 && (!o.link_path.empty() || o.vanish_after_ms >= 0)) usage("--tcp serves no pty");
  return o;
}

using NowFn = uint32_t (*)();

bool running(const Options& options, uint32_t now) {
  return !stop_requested && now < static_cast<uint32_t>(options.exit_after_ms);
}

// Reads what is there on fd (waiting up to 2 ms) into the peer; false when the other end closed.
bool pump(Peer& peer, int fd, NowFn now_ms) {
  pollfd p{fd, POLLIN, 0};
  if (::poll(&p, 1, 2) > 0 && (p.revents & (POLLIN | POLLHUP | POLLERR)) != 0) {
    uint8_t buffer[512];
    ssize_t n = ::read(fd, buffer, sizeof buffer);
    if (n > 0) peer.receive(buffer, static_cast<size_t>(n), now_ms());
    if (n == 0 || (n < 0 && errno != EAGAIN && errno != EINTR)) return false;
  }
  peer.poll(now_ms());
  return true;
}

void serve_pty(Peer& peer, const Options& options, NowFn now_ms) {
  Pty pty = open_pty_pair(options.link_path);
  peer.set_fd(pty.master);
  std::printf("PTY %s\n", pty.path.c_str());
  std::fflush(stdout);
  long vanished_at = -1;
  while (running(options, now_ms())) {
    const uint32_t now = now_ms();
    if (options.vanish_after_ms >= 0 && vanished_at < 0 && now >= options.vanish_after_ms) {
      close_pty(pty, options.link_path);
      peer.set_fd(-1);
      vanished_at = now;
    }
    if (vanished_at >= 0 && pty.master < 0 && now >= vanished_at + options.return_after_ms) {
      pty = open_pty_pair(options.link_path);
      peer.set_fd(pty.master);
      std::printf("PTY %s\n", pty.path.c_str());
      std::fflush(stdout);
    }
    if (pty.master < 0) {
      ::usleep(5000);
      continue;
    }
    pump(peer, pty.master, now_ms);  // the peer holds the slave open: no hang-up to see
  }
  if (pty.master >= 0) close_pty(pty, options.link_path);
}

// One client at a time on 127.0.0.1 (like ser2net); a new client gets the same rig.
void serve_tcp(Peer& peer, const Options& options, NowFn now_ms) {
  int listener = ::socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
  int one = 1;
  ::setsockopt(listener, SOL_SOCKET, SO_REUSEADDR, &one, sizeof one);
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  addr.sin_port = htons(static_cast<uint16_t>(options.tcp_port));
  if (::bind(listener, reinterpret_cast<sockaddr*>(&addr), sizeof addr) != 0 || ::listen(listener, 1) != 0) {
    std::perror("goniocal_loopback_peer: tcp");
    std::exit(1);
  }
  socklen_t len = sizeof addr;
  ::getsockname(listener, reinterpret_cast<sockaddr*>(&addr), &len);
  std::printf("TCP 127.0.0.1:%u\n", static_cast<unsigned>(ntohs(addr.sin_port)));
  std::fflush(stdout);
  int client = -1;
  while (running(options, now_ms())) {
    if (client < 0) {
      pollfd p{listener, POLLIN, 0};
      if (::poll(&p, 1, 5) > 0) {
        client = ::accept4(listener, nullptr, nullptr, SOCK_NONBLOCK | SOCK_CLOEXEC);
        ::setsockopt(client, IPPROTO_TCP, TCP_NODELAY, &one, sizeof one);
        peer.set_fd(client);
      }
      peer.poll(now_ms());
      continue;
    }
    if (!pump(peer, client, now_ms)) {
      ::close(client);
      client = -1;
      peer.set_fd(-1);
    }
  }
  if (client >= 0) ::close(client);
  ::close(listener);
}

std::chrono::steady_clock::time_point start_time;
uint32_t elapsed_ms() {
  return static_cast<uint32_t>(
      std::chrono::duration_cast<std::chrono::milliseconds>(std::chrono::steady_clock::now() - start_time).count());
}

}  // namespace

int main(int argc, char** argv) {
  Options options = parse(argc, argv);
  std::signal(SIGTERM, on_signal);
  std::signal(SIGINT, on_signal);
  std::signal(SIGPIPE, SIG_IGN);
  start_time = std::chrono::steady_clock::now();
  Peer peer(options);
  if (options.tcp_port >= 0) {
    serve_tcp(peer, options, elapsed_ms);
  } else {
    serve_pty(peer, options, elapsed_ms);
  }
  return 0;
}
