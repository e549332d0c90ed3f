// goniocal_loopback_peer: a small stand-in rig on a pseudo-terminal, built on the same protocol
// library as the firmware. It answers every command (motion completes after --move-ms), keeps
// counters that show whether a command ran twice, and can misbehave on purpose:
//   --drop P / --corrupt P   lose / flip bytes in both directions with probability P
//   --protocol-major N       announce protocol version N in IDENTIFY
//   --protocol-minor N       announce minor version N and send its (shorter) payloads
//   --message-table-hash H   announce message table hash H (hex) in IDENTIFY
//   --header-version N       send frames whose header carries version N
//   --garbage                answer every input with random bytes instead of the protocol
//   --silent                 read everything, answer nothing
//   --vanish-after-ms T --return-after-ms U   close the pty at T, offer a new one U ms later
//   --tcp PORT               serve 127.0.0.1:PORT (0: any free port) instead of a pty
// It prints "PTY <path>" (or "TCP 127.0.0.1:<port>") once ready, and keeps --link PATH
// pointing at the current pty.
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <csignal>
#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <random>
#include <string>
#include <vector>

#include "endpoints.h"
#include "loopback_rig.h"

namespace {

volatile sig_atomic_t stop_requested = 0;
void on_signal(int) { stop_requested = 1; }

struct Options {
  goniocal::loopback::RigBehaviour rig;
  std::string link_path;
  long vanish_after_ms = -1, return_after_ms = 500, exit_after_ms = 300000;
  int tcp_port = -1;  // >= 0: serve TCP on 127.0.0.1 instead of a pty (0 = any free port)
};

using goniocal::sim::RawPty;

// The emulator's pty (the peer holds the slave open, so the master never sees a hang-up between
// host sessions), and --link pointing at it.
RawPty open_pty_pair(const std::string& link_path) {
  RawPty p;
  try {
    p = goniocal::sim::open_raw_pty();
  } catch (const std::exception& e) {
    std::fprintf(stderr, "goniocal_loopback_peer: %s\n", e.what());
    std::exit(1);
  }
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

void close_pty(RawPty& p, const std::string& link_path) {
  if (!link_path.empty()) ::unlink(link_path.c_str());
  goniocal::sim::close_pty(p);
}

[[noreturn]] void usage(const char* why) {
  std::fprintf(stderr,
               "goniocal_loopback_peer: %s\nusage: goniocal_loopback_peer [--link PATH] [--drop P] [--corrupt P] "
               "[--seed N] [--protocol-major N] [--protocol-minor N] [--message-table-hash HEX] [--header-version N] [--garbage] [--silent] [--move-ms MS] "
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
    else if (a == "--drop") o.rig.drop = std::stod(value());
    else if (a == "--corrupt") o.rig.corrupt = std::stod(value());
    else if (a == "--seed") o.rig.seed = std::stoull(value());
    else if (a == "--protocol-major") o.rig.protocol_major = std::stoi(value());
    else if (a == "--protocol-minor") o.rig.protocol_minor = std::stoi(value());
    else if (a == "--message-table-hash") o.rig.message_table_hash = std::stol(value(), nullptr, 16);
    else if (a == "--header-version") o.rig.header_version = std::stoi(value());
    else if (a == "--garbage") o.rig.garbage = true;
    else if (a == "--silent") o.rig.silent = true;
    else if (a == "--move-ms") o.rig.move_ms = std::stol(value());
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
bool pump(goniocal::loopback::LoopbackRig& peer, int fd, NowFn now_ms) {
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

void serve_pty(goniocal::loopback::LoopbackRig& peer, const Options& options, NowFn now_ms) {
  RawPty pty = open_pty_pair(options.link_path);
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
void serve_tcp(goniocal::loopback::LoopbackRig& peer, const Options& options, NowFn now_ms) {
  int listener = -1, port = -1;
  try {
    listener = goniocal::sim::listen_tcp_loopback(options.tcp_port, port);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "goniocal_loopback_peer: %s\n", e.what());
    std::exit(1);
  }
  int one = 1;
  std::printf("TCP 127.0.0.1:%d\n", port);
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
  goniocal::loopback::LoopbackRig peer(options.rig);
  if (options.tcp_port >= 0) {
    serve_tcp(peer, options, elapsed_ms);
  } else {
    serve_pty(peer, options, elapsed_ms);
  }
  return 0;
}
