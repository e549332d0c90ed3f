// host/web's server over real loopback sockets: routes, the token and CSRF rules, and a clear 4xx
// with a JSON body for every bad request (malformed, too long, wrong method, wrong origin).
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>
#include <string>

#include "io/error.h"
#include "raw_http.h"
#include "web/server.h"

using namespace goniocal::web;
using goniocal::testing::send_raw;

namespace {

int status_of(const std::string& response) {
  if (response.rfind("HTTP/1.1 ", 0) != 0) return -1;
  return std::stoi(response.substr(9, 3));
}
std::string body_of(const std::string& response) {
  const auto end = response.find("\r\n\r\n");
  return end == std::string::npos ? "" : response.substr(end + 4);
}

std::string request(const std::string& method, const std::string& target, const std::string& headers = "",
                    const std::string& body = "") {
  return method + " " + target + " HTTP/1.1\r\nHost: 127.0.0.1\r\nConnection: close\r\n" + headers +
         (body.empty() && method != "POST" && method != "PUT" && method != "PATCH" ? "" : "Content-Length: " + std::to_string(body.size()) + "\r\n") + "\r\n" + body;
}

class WebServer : public ::testing::Test {
 protected:
  void SetUp() override {
    ServerOptions o = server_options("127.0.0.1:0", "");
    server_ = std::make_unique<Server>(o);
    server_->get("/hello", [](const Request& r) { return Response{200, "text/plain", "hello " + (r.query.count("name") ? r.query.at("name") : std::string("you"))}; });
    server_->post("/api/set", [this](const Request& r) {
      ++posts_;
      return Response{200, "application/json", nlohmann::json{{"got", nlohmann::json::parse(r.body)}}.dump()};
    });
    server_->get("/throws", [](const Request&) -> Response { throw goniocal::Error(goniocal::ErrorKind::bad_input, "exposure: not a number"); });
    server_->start();
    port_ = server_->port();
    token_ = server_->options().token;
  }
  std::string post(const std::string& headers, const std::string& body = "{\"exposure_us\": 100}") {
    return send_raw(port_, request("POST", "/api/set", headers, body));
  }
  std::unique_ptr<Server> server_;
  int port_ = 0;
  std::string token_;
  int posts_ = 0;
};

TEST_F(WebServer, ServesItsRoutesOnLoopbackWithoutATokenForReads) {
  EXPECT_GT(port_, 0);
  EXPECT_EQ(server_->url(), "http://127.0.0.1:" + std::to_string(port_) + "/");
  const std::string r = send_raw(port_, request("GET", "/hello?name=rig"));
  EXPECT_EQ(status_of(r), 200) << r;
  EXPECT_EQ(body_of(r), "hello rig");
  EXPECT_NE(r.find("X-Content-Type-Options: nosniff"), std::string::npos) << r;
  EXPECT_EQ(r.find("Access-Control-Allow"), std::string::npos) << "no CORS: " << r;
  EXPECT_EQ(status_of(send_raw(port_, request("HEAD", "/hello"))), 200);
}

TEST_F(WebServer, APostNeedsTheTokenHeaderJsonAndNoForeignOrigin) {
  const std::string json = "Content-Type: application/json\r\n";
  const std::string token = "X-Goniocal-Token: " + token_ + "\r\n";
  std::string r = post(token + json);
  EXPECT_EQ(status_of(r), 200) << r;
  EXPECT_EQ(nlohmann::json::parse(body_of(r))["got"]["exposure_us"], 100);
  EXPECT_EQ(posts_, 1);
  // Without the token, with a wrong one, with it only in the URL (what a cross-site form can do): 401.
  r = post(json);
  EXPECT_EQ(status_of(r), 401) << r;
  EXPECT_NE(nlohmann::json::parse(body_of(r))["error"].get<std::string>().find("X-Goniocal-Token"), std::string::npos);
  EXPECT_EQ(status_of(post("X-Goniocal-Token: " + std::string(token_.size(), '0') + "\r\n" + json)), 401);
  EXPECT_EQ(status_of(send_raw(port_, request("POST", "/api/set?token=" + token_, json, "{}"))), 401);
  // Another site's page (its Origin), or a form's content type: 403 and 415.
  r = post(token + json + "Origin: http://evil.example\r\n");
  EXPECT_EQ(status_of(r), 403) << r;
  EXPECT_NE(body_of(r).find("evil.example"), std::string::npos) << r;
  EXPECT_EQ(status_of(post(token + json + "Origin: http://127.0.0.1\r\n")), 200);
  EXPECT_EQ(status_of(post(token + "Content-Type: application/x-www-form-urlencoded\r\n", "exposure_us=1")), 415);
  EXPECT_EQ(status_of(post(token + "Content-Type: text/plain\r\n")), 415);
  EXPECT_EQ(posts_, 2) << "a refused POST reached its handler";
  // A body over the limit: 413; a body that is no JSON: the handler's error, 500 with its message, server alive.
  EXPECT_EQ(status_of(post(token + json, std::string(100 * 1024, ' '))), 413);
  r = post(token + json, "{not json");
  EXPECT_EQ(status_of(r), 500) << r;
  EXPECT_EQ(status_of(send_raw(port_, request("GET", "/hello"))), 200);
}

TEST_F(WebServer, EveryBadRequestIsAClear4xx) {
  auto error_of = [](const std::string& r) { return nlohmann::json::parse(body_of(r))["error"].get<std::string>(); };
  std::string r = send_raw(port_, request("GET", "/nowhere"));
  EXPECT_EQ(status_of(r), 404);
  EXPECT_NE(error_of(r).find("/nowhere"), std::string::npos);
  r = send_raw(port_, request("GET", "/api/set"));
  EXPECT_EQ(status_of(r), 405) << r;
  EXPECT_EQ(status_of(send_raw(port_, request("POST", "/hello", "X-Goniocal-Token: " + token_ + "\r\nContent-Type: application/json\r\n", "{}"))), 405);
  for (const char* method : {"PUT", "DELETE", "OPTIONS", "PATCH"}) {
    r = send_raw(port_, request(method, "/api/set", "Origin: http://evil.example\r\n"));
    EXPECT_EQ(status_of(r), 405) << method << ": " << r;
    EXPECT_EQ(r.find("Access-Control-Allow"), std::string::npos) << r;
  }
  // A DNS-rebound name pointing at loopback: refused by its Host.
  r = send_raw(port_, "GET /hello HTTP/1.1\r\nHost: evil.example:80\r\nConnection: close\r\n\r\n");
  EXPECT_EQ(status_of(r), 403) << r;
  // Malformed: garbage request line, HTTP/1.1 without Host, an URI and a header over the limits.
  for (const std::string& raw : {std::string("NONSENSE\r\n\r\n"), std::string("GET /hello HTTP/1.1\r\nConnection: close\r\n\r\n"),
                                 "GET /" + std::string(20000, 'a') + " HTTP/1.1\r\nHost: 127.0.0.1\r\nConnection: close\r\n\r\n",
                                 "GET /hello HTTP/1.1\r\nHost: 127.0.0.1\r\nConnection: close\r\nX-Big: " + std::string(20000, 'b') + "\r\n\r\n",
                                 std::string("GET /hello HTTP/1.1\r\nHost: 127.0.0.1\r\nConnection: close\r\nContent-Length: -5\r\n\r\n")}) {
    r = send_raw(port_, raw);
    const int status = status_of(r);
    EXPECT_TRUE(status >= 400 && status < 500) << raw.substr(0, 60) << ": " << r.substr(0, 200);
  }
  // A handler's bad-input error: 400 with its message.
  r = send_raw(port_, request("GET", "/throws"));
  EXPECT_EQ(status_of(r), 400);
  EXPECT_EQ(error_of(r), "exposure: not a number");
  EXPECT_EQ(status_of(send_raw(port_, request("GET", "/hello"))), 200) << "the server survives all of it";
}

TEST(WebServerOptions, AnyAddressButLoopbackNeedsTheTokenForEveryRequest) {
  const ServerOptions o = server_options("0.0.0.0:8080", "a-token-of-sixteen-chars");
  EXPECT_TRUE(o.token_for_reads);
  Request r{"GET", "/api/spot", {}, {{"host", "rig-pc:8080"}}, ""};
  auto refused = check_request(o, r);
  ASSERT_TRUE(refused);
  EXPECT_EQ(refused->status, 401);
  r.query["token"] = "a-token-of-sixteen-chars";
  EXPECT_FALSE(check_request(o, r));
  r.query.clear();
  r.headers["x-goniocal-token"] = "a-token-of-sixteen-chars";
  EXPECT_FALSE(check_request(o, r));
  EXPECT_FALSE(server_options("127.0.0.1:8080", "").token_for_reads);
  EXPECT_EQ(server_options("127.0.0.1:8080", "").token.size(), 32u);
  EXPECT_NE(server_options("127.0.0.1:8080", "").token, server_options("127.0.0.1:8080", "").token);
}

TEST(WebServerOptions, BadListenAddressesAndTokensAreUsageErrorsNamingThem) {
  for (const std::string bad : {"8080", "127.0.0.1", ":8080", "127.0.0.1:", "127.0.0.1:99999", "127.0.0.1:http", "h:-1"}) {
    try {
      parse_listen(bad);
      ADD_FAILURE() << bad << " accepted";
    } catch (const goniocal::Error& e) {
      EXPECT_EQ(e.kind(), goniocal::ErrorKind::usage);
      EXPECT_NE(std::string(e.what()).find("'" + bad + "'"), std::string::npos) << e.what();
    }
  }
  EXPECT_EQ(parse_listen("[::1]:80").host, "::1");
  EXPECT_THROW(server_options("127.0.0.1:80", "short"), goniocal::Error);
  EXPECT_THROW(server_options("127.0.0.1:80", "has spaces in it, too many"), goniocal::Error);
}

TEST(WebServerOptions, AnAddressInUseIsADeviceErrorNamingIt) {
  Server first(server_options("127.0.0.1:0", ""));
  first.start();
  Server second(server_options("127.0.0.1:" + std::to_string(first.port()), ""));
  try {
    second.start();
    FAIL() << "two servers on one port";
  } catch (const goniocal::Error& e) {
    EXPECT_EQ(e.kind(), goniocal::ErrorKind::device);
    EXPECT_NE(std::string(e.what()).find("127.0.0.1:" + std::to_string(first.port())), std::string::npos) << e.what();
  }
}

}  // namespace
