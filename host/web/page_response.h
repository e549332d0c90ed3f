// The pages' files as responses: one of host/web/page/ (compiled in), and Debian's chart.js from
// its installed file (libjs-chart.js: nothing from a CDN, nothing vendored).
#pragma once

#include <string>

#include "web/server.h"

namespace goniocal::web {

// host/web/page/NAME with its content type; 404 when there is no such file. In an .html file,
// "@TOKEN@" becomes `token` (what the page's POSTs and, off loopback, its reads carry).
Response page_file(const std::string& name, const std::string& token = "");
// Adds GET /js/chart.js (Debian's /usr/share/javascript/chart.js/chart.min.js) to `server`.
void serve_chart_js(Server& server);

}  // namespace goniocal::web
