// The HTTP/1.1 server behind goniocal's pages (issue 18): serves, and nothing else. Built on
// Debian's cpp-httplib (libcpp-httplib-dev: plain HTTP/1.1 with a bounded thread pool and read
// and write timeouts, so a slow or stalled client is dropped and never holds a caller).
//
// Security, checked on every request before any handler runs (check_request):
// - it listens on 127.0.0.1 unless told another address; listening anywhere else needs a token;
// - with a token required for reads, every request carries it (header X-Goniocal-Token, or
//   ?token= for what a page loads through <img>); without one (loopback), reads are open;
// - every state change is a POST with the token in the X-Goniocal-Token header (never the URL:
//   a header a cross-site form or <img> cannot send, which is the CSRF protection), a JSON body,
//   and an Origin, when the browser sends one, that is this server; no CORS headers, ever;
// - on loopback the Host header must name the loopback (a DNS-rebound name is refused);
// - every refusal is a 4xx with a JSON body {"error": "..."} that says what was wrong.
#pragma once

#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <string>

namespace goniocal::web {

struct ListenAddress {
  std::string host = "127.0.0.1";
  int port = 8080;  // 0: any free port (port() tells which)
};

// "HOST:PORT" ("127.0.0.1:8080", "0.0.0.0:8080", "localhost:0"). Throws Error(usage) naming the text.
ListenAddress parse_listen(const std::string& text);
bool is_loopback_host(const std::string& host);
// 128 random bits as 32 hex digits (from the kernel's random source).
std::string new_token();

struct Request {
  std::string method;  // GET, HEAD or POST
  std::string path;
  std::map<std::string, std::string> query;
  std::map<std::string, std::string> headers;  // names lower-case
  std::string body;
};

struct Response {
  int status = 200;
  std::string content_type = "application/json";
  std::string body;
};
Response json_error(int status, const std::string& message);

struct ServerOptions {
  ListenAddress listen;
  std::string token;                // what POSTs (and, if token_for_reads, every request) must carry
  bool token_for_reads = false;     // set whenever the address is not loopback
  std::size_t max_body_bytes = 64 * 1024;
  int client_timeout_ms = 3000;     // a client that sends or reads nothing this long is dropped
};

// The options as goniocal's commands take them: loopback needs no token for reads; any other
// address needs one (the given one, or a new one). Throws Error(usage) for an empty given token.
ServerOptions server_options(const std::string& listen, const std::string& token);

// The security rules above on one request; nullopt: it may proceed to its handler.
std::optional<Response> check_request(const ServerOptions& options, const Request& request);

using Handler = std::function<Response(const Request&)>;

class Server {
 public:
  explicit Server(ServerOptions options);
  ~Server();
  Server(const Server&) = delete;
  Server& operator=(const Server&) = delete;

  // Exact paths. A handler that throws answers 500 with the message (never crashes the server).
  void get(const std::string& path, Handler handler);
  void post(const std::string& path, Handler handler);
  // Every GET path that starts with `prefix` and has no exact route (the handler checks the rest).
  void get_prefix(const std::string& prefix, Handler handler);

  // Binds (throws Error(device) naming the address when it cannot) and serves on threads of its own.
  void start();
  void stop();
  int port() const;
  // What to open in a browser: http://HOST:PORT/ with ?token= when reads need it.
  std::string url() const;
  const ServerOptions& options() const { return options_; }
  Response handle(const Request& request) const;  // check_request, then the route (for tests)

 private:
  struct Impl;
  ServerOptions options_;
  std::map<std::string, Handler> gets_, posts_, get_prefixes_;
  std::unique_ptr<Impl> impl_;
};

}  // namespace goniocal::web
