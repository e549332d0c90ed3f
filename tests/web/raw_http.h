// Test support for the web tests: raw HTTP/1.1 over a loopback socket, exactly as given.
#pragma once

#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <string>
#include <utility>

namespace goniocal::testing {

// Sends `raw` to 127.0.0.1:port as it is and returns everything the server answers until it closes.
inline std::string send_raw(int port, const std::string& raw) {
  const int fd = socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_port = htons(static_cast<uint16_t>(port));
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  if (connect(fd, reinterpret_cast<sockaddr*>(&a), sizeof a) != 0) {
    close(fd);
    return "connect failed";
  }
  std::size_t sent = 0;
  while (sent < raw.size()) {
    const ssize_t n = send(fd, raw.data() + sent, raw.size() - sent, MSG_NOSIGNAL);
    if (n <= 0) break;
    sent += static_cast<std::size_t>(n);
  }
  // Until the whole response is in (headers and Content-Length bytes), or the server closes.
  std::string out;
  char buf[4096];
  for (ssize_t n; (n = recv(fd, buf, sizeof buf, 0)) > 0;) {
    out.append(buf, static_cast<std::size_t>(n));
    const auto end = out.find("\r\n\r\n");
    if (end == std::string::npos) continue;
    if (raw.rfind("HEAD ", 0) == 0) break;
    const auto length = out.find("Content-Length: ");
    if (length != std::string::npos && length < end &&
        out.size() >= end + 4 + std::stoul(out.substr(length + 16, out.find("\r\n", length) - length - 16)))
      break;
  }
  close(fd);
  return out;
}

// One HTTP/1.1 exchange with Connection: close; returns the status (-1: no HTTP answer) and body.
inline std::pair<int, std::string> http(int port, const std::string& method, const std::string& target,
                                        const std::string& headers = "", const std::string& body = "") {
  const std::string out = send_raw(
      port, method + " " + target + " HTTP/1.1\r\nHost: 127.0.0.1:" + std::to_string(port) + "\r\nConnection: close\r\n" +
                headers + "Content-Length: " + std::to_string(body.size()) + "\r\n\r\n" + body);
  const auto end = out.find("\r\n\r\n");
  if (out.rfind("HTTP/1.1 ", 0) != 0 || end == std::string::npos) return {-1, out};
  return {std::stoi(out.substr(9, 3)), out.substr(end + 4)};
}

}  // namespace goniocal::testing
