#include "web/server.h"

#include <httplib.h>

#include <nlohmann/json.hpp>
#include <cerrno>
#include <cstring>
#include <atomic>
#include <random>
#include <thread>

#include "io/error.h"

namespace goniocal::web {
namespace {

constexpr const char* token_header = "x-goniocal-token";

bool equal_in_constant_time(const std::string& a, const std::string& b) {
  if (a.size() != b.size()) return false;
  unsigned char diff = 0;
  for (std::size_t i = 0; i < a.size(); ++i) diff |= static_cast<unsigned char>(a[i] ^ b[i]);
  return diff == 0;
}

std::string find(const std::map<std::string, std::string>& map, const std::string& key) {
  const auto it = map.find(key);
  return it == map.end() ? std::string() : it->second;
}

// The host part of a Host header or an Origin's authority: "[::1]:80" -> "::1", "a:80" -> "a".
std::string host_of(std::string authority) {
  if (!authority.empty() && authority.front() == '[') {
    const auto close = authority.find(']');
    return close == std::string::npos ? authority : authority.substr(1, close - 1);
  }
  const auto colon = authority.rfind(':');
  return colon == std::string::npos ? authority : authority.substr(0, colon);
}

}  // namespace

ListenAddress parse_listen(const std::string& text) {
  const auto colon = text.rfind(':');
  if (colon == std::string::npos || colon == 0 || colon + 1 == text.size())
    throw Error(ErrorKind::usage, "--listen '" + text + "': expected HOST:PORT, e.g. 127.0.0.1:8080");
  ListenAddress a;
  a.host = text.substr(0, colon);
  if (a.host.size() > 2 && a.host.front() == '[' && a.host.back() == ']') a.host = a.host.substr(1, a.host.size() - 2);
  const std::string port = text.substr(colon + 1);
  if (port.size() > 5 || port.find_first_not_of("0123456789") != std::string::npos || std::stoi(port) > 65535)
    throw Error(ErrorKind::usage, "--listen '" + text + "': port '" + port + "' is not a number 0..65535");
  a.port = std::stoi(port);
  return a;
}

bool is_loopback_host(const std::string& host) {
  return host == "localhost" || host == "::1" || host.rfind("127.", 0) == 0;
}

std::string new_token() {
  std::random_device random("/dev/urandom");
  std::string token;
  for (int i = 0; i < 4; ++i) {
    char part[9];
    std::snprintf(part, sizeof part, "%08x", static_cast<unsigned>(random()));
    token += part;
  }
  return token;
}

Response json_error(int status, const std::string& message) {
  return {status, "application/json", nlohmann::json{{"error", message}}.dump() + "\n"};
}

ServerOptions server_options(const std::string& listen, const std::string& token) {
  ServerOptions o;
  o.listen = parse_listen(listen);
  if (token.find_first_not_of("0123456789abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ-_") != std::string::npos)
    throw Error(ErrorKind::usage, "--token: only letters, digits, '-' and '_'");
  o.token = token.empty() ? new_token() : token;
  if (o.token.size() < 16) throw Error(ErrorKind::usage, "--token: at least 16 characters");
  o.token_for_reads = !is_loopback_host(o.listen.host);
  return o;
}

std::optional<Response> check_request(const ServerOptions& options, const Request& request) {
  const bool post = request.method == "POST";
  if (!post && request.method != "GET" && request.method != "HEAD")
    return json_error(405, request.method + " is not served here: only GET and POST (no CORS, no preflight)");
  const std::string host = find(request.headers, "host");
  if (host.empty()) return json_error(400, "no Host header");
  if (is_loopback_host(options.listen.host) && !is_loopback_host(host_of(host)))
    return json_error(403, "Host '" + host + "' is not this loopback server");
  const std::string length = find(request.headers, "content-length");
  if (!length.empty() && (length.size() > 18 || length.find_first_not_of("0123456789") != std::string::npos))
    return json_error(400, "Content-Length '" + length.substr(0, 40) + "' is not a byte count");
  const std::string header_token = find(request.headers, token_header);
  if (options.token_for_reads || post) {
    const std::string given = post ? header_token : (header_token.empty() ? find(request.query, "token") : header_token);
    if (given.empty())
      return json_error(401, post ? "a POST needs the token in the X-Goniocal-Token header"
                                  : "this server needs the token (?token= or the X-Goniocal-Token header)");
    if (!equal_in_constant_time(given, options.token)) return json_error(401, "wrong token");
  }
  if (post) {
    const std::string origin = find(request.headers, "origin");
    if (!origin.empty() && origin != "http://" + host)
      return json_error(403, "Origin '" + origin + "' is not this server (http://" + host + ")");
    const std::string type = find(request.headers, "content-type");
    if (type.rfind("application/json", 0) != 0)
      return json_error(415, "a POST's body must be application/json, not '" + type + "'");
    if (request.body.size() > options.max_body_bytes)
      return json_error(413, "body over " + std::to_string(options.max_body_bytes) + " bytes");
  }
  return std::nullopt;
}

struct Server::Impl {
  httplib::Server http;
  std::thread thread;
  std::atomic<bool> ended{false};
  int port = 0;
};

Server::Server(ServerOptions options) : options_(std::move(options)), impl_(std::make_unique<Impl>()) {}

Server::~Server() { stop(); }

void Server::get(const std::string& path, Handler handler) { gets_[path] = std::move(handler); }
void Server::post(const std::string& path, Handler handler) { posts_[path] = std::move(handler); }
void Server::get_prefix(const std::string& prefix, Handler handler) { get_prefixes_[prefix] = std::move(handler); }

Response Server::handle(const Request& request) const {
  if (auto refused = check_request(options_, request)) return *refused;
  const auto& routes = request.method == "POST" ? posts_ : gets_;
  const Handler* handler = nullptr;
  if (const auto route = routes.find(request.path); route != routes.end()) handler = &route->second;
  if (!handler && request.method != "POST") {
    for (const auto& [prefix, h] : get_prefixes_)
      if (request.path.rfind(prefix, 0) == 0) handler = &h;
  }
  if (!handler) {
    const auto& other = request.method == "POST" ? gets_ : posts_;
    if (other.count(request.path)) return json_error(405, request.path + " does not take " + request.method);
    return json_error(404, "no " + request.path + " here");
  }
  try {
    return (*handler)(request);
  } catch (const Error& e) {
    const int status = e.kind() == ErrorKind::bad_input || e.kind() == ErrorKind::usage ? 400 : 500;
    return json_error(status, e.what());
  } catch (const std::exception& e) {
    return json_error(500, e.what());
  }
}

void Server::start() {
  httplib::Server& http = impl_->http;
  http.new_task_queue = [] { return new httplib::ThreadPool(4); };
  const auto timeout = std::chrono::milliseconds(options_.client_timeout_ms);
  http.set_read_timeout(timeout);
  http.set_write_timeout(timeout);
  http.set_keep_alive_timeout(std::max<time_t>(1, options_.client_timeout_ms / 1000));
  http.set_payload_max_length(options_.max_body_bytes);
  // httplib's default also sets SO_REUSEPORT, which lets a second server share the port silently.
  http.set_socket_options([](socket_t sock) {
    int yes = 1;
    setsockopt(sock, SOL_SOCKET, SO_REUSEADDR, &yes, sizeof yes);
  });
  auto serve = [this](const httplib::Request& in, httplib::Response& out) {
    Request request;
    request.method = in.method;
    request.path = in.path;
    for (const auto& [k, v] : in.params) request.query.emplace(k, v);
    for (const auto& [k, v] : in.headers) {
      std::string name = k;
      for (char& c : name) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
      request.headers.emplace(name, v);
    }
    request.body = in.body;
    const Response r = handle(request);
    out.status = r.status;
    out.set_content(r.body, r.content_type.c_str());
    out.set_header("Cache-Control", "no-store");
    out.set_header("X-Content-Type-Options", "nosniff");
    out.set_header("X-Frame-Options", "DENY");
    out.set_header("Content-Security-Policy", "default-src 'self'; img-src 'self' blob:; frame-ancestors 'none'");
  };
  for (const char* method : {"GET", "POST", "PUT", "DELETE", "OPTIONS", "PATCH"}) {
    const std::string m = method;
    auto any = [serve, m](const httplib::Request& in, httplib::Response& out) {
      httplib::Request copy = in;
      copy.method = m;
      serve(copy, out);
    };
    if (m == "GET") http.Get(".*", serve);
    else if (m == "POST") http.Post(".*", serve);
    else if (m == "PUT") http.Put(".*", any);
    else if (m == "DELETE") http.Delete(".*", any);
    else if (m == "OPTIONS") http.Options(".*", any);
    else http.Patch(".*", any);
  }
  // httplib's own refusals (malformed request line, a header or URI too long, a body over the
  // limit) keep their 4xx status and get a body that says so.
  http.set_error_handler([](const httplib::Request&, httplib::Response& out) {
    if (out.body.empty())
      out.set_content(json_error(out.status, "HTTP " + std::to_string(out.status) + ": the request was malformed, too "
                                                                         "long or too large").body,
                      "application/json");
  });
  const std::string where = options_.listen.host + ":" + std::to_string(options_.listen.port);
  if (options_.listen.port == 0) {
    impl_->port = http.bind_to_any_port(options_.listen.host);
    if (impl_->port <= 0) throw Error(ErrorKind::device, "cannot listen on " + where + ": " + std::strerror(errno));
  } else {
    if (!http.bind_to_port(options_.listen.host, options_.listen.port))
      throw Error(ErrorKind::device, "cannot listen on " + where + ": " + std::strerror(errno) + " (in use, or not an address of this machine)");
    impl_->port = options_.listen.port;
  }
  impl_->thread = std::thread([this] {
    impl_->http.listen_after_bind();
    impl_->ended = true;
  });
  // httplib's stop() does nothing before its loop runs: return only once it does.
  while (!http.is_running() && !impl_->ended) std::this_thread::sleep_for(std::chrono::milliseconds(1));
}

void Server::stop() {
  if (!impl_->thread.joinable()) return;
  impl_->http.stop();
  impl_->thread.join();
}

int Server::port() const { return impl_->port; }

std::string Server::url() const {
  const std::string& h = options_.listen.host;
  const std::string host = h == "0.0.0.0" || h == "::" ? "127.0.0.1" : (h.find(':') != std::string::npos ? "[" + h + "]" : h);
  return "http://" + host + ":" + std::to_string(port()) + "/" + (options_.token_for_reads ? "?token=" + options_.token : "");
}

}  // namespace goniocal::web
