// What an emulated peer serves on this machine: the serial line on a pseudo-terminal and/or a
// TCP port on 127.0.0.1, and the control socket (a Unix socket: one command per line, one reply
// line each). Shared by goniocal-emulator, goniocal-rig-emulator and the tests' loop-back peer.
// Every descriptor is non-blocking; errors throw std::runtime_error naming what failed.
#pragma once

#include <poll.h>

#include <functional>
#include <map>
#include <string>
#include <vector>

namespace goniocal::sim {

// A pty in raw mode (no echo, no line discipline). The peer holds the slave open itself, so the
// pty survives hosts that come and go and the raw mode stays in force for the next opener.
struct RawPty {
  int master = -1, slave = -1;
  std::string path;  // the slave's name, what the host opens
};
RawPty open_raw_pty();
void close_pty(RawPty& pty);

// A listening TCP socket on 127.0.0.1:port (0: any free port); `bound_port` gets the port.
int listen_tcp_loopback(int port, int& bound_port);

// The control socket at `path` (replacing a stale one); removed again when this goes away.
class ControlServer {
 public:
  explicit ControlServer(std::string path);
  ~ControlServer();
  ControlServer(const ControlServer&) = delete;
  ControlServer& operator=(const ControlServer&) = delete;

  const std::string& path() const { return path_; }
  // Accepts new clients and answers each complete line (without its "\r\n") with
  // `answer(line) + "\n"`; never blocks.
  void service(const std::function<std::string(const std::string&)>& answer);
  // The descriptors to wait on for a new client or command.
  void add_poll_fds(std::vector<pollfd>& fds) const;

 private:
  std::string path_;
  int listen_fd_ = -1;
  std::vector<int> clients_;
  std::map<int, std::string> pending_;  // each client's bytes after its last newline
};

}  // namespace goniocal::sim
