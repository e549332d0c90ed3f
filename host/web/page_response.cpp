#include "web/page_response.h"

#include <fstream>
#include <sstream>

#include "web/page_files.h"

namespace goniocal::web {
namespace {

bool ends_with(const std::string& s, const std::string& suffix) {
  return s.size() >= suffix.size() && s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
}

}  // namespace

Response page_file(const std::string& name, const std::string& token) {
  const auto& files = page_files();
  const auto it = files.find(name);
  if (it == files.end()) return json_error(404, "no " + name + " here");
  Response r{200, "text/html; charset=utf-8", it->second};
  if (ends_with(name, ".js")) r.content_type = "text/javascript";
  if (ends_with(name, ".css")) r.content_type = "text/css";
  if (ends_with(name, ".html")) {
    const std::string mark = "@TOKEN@";
    const auto at = r.body.find(mark);
    if (at != std::string::npos) r.body.replace(at, mark.size(), token);
  }
  return r;
}

void serve_chart_js(Server& server) {
  server.get("/js/chart.js", [](const Request&) {
    std::ifstream in("/usr/share/javascript/chart.js/chart.min.js", std::ios::binary);
    if (!in) return json_error(404, "chart.js is not installed (Debian package libjs-chart.js)");
    std::ostringstream body;
    body << in.rdbuf();
    return Response{200, "text/javascript", body.str()};
  });
}

}  // namespace goniocal::web
