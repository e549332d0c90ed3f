// `goniocal serve RUN_DIR` on a run directory made here (a plan, a journal with a fault note, a
// report figure), and `goniocal run --serve` on a short run against the emulated rig: the JSON
// API says what the directory holds, only the run directory's plain files are served (traversal,
// encoded traversal, symbolic links and hidden temporaries refused), and headless Chromium's DOM
// shows the progress and the fault.
#include <gtest/gtest.h>

#include <sys/socket.h>
#include <unistd.h>

#include <fstream>
#include <nlohmann/json.hpp>
#include <regex>
#include <string>

#include "acquisition/journal.h"
#include "acquisition/plan.h"
#include "browser.h"
#include "child_process.h"
#include "emulated_rig.h"
#include "imageio/image_codec.h"
#include "raw_http.h"

namespace goniocal {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using testing::ChildProcess;
using testing::http;
using testing::TempDir;

// The port of the URL a goniocal command printed on the line starting with `prefix`.
int port_of(ChildProcess& p, const std::string& prefix, std::string* url = nullptr) {
  const auto line = p.wait_for_line(prefix, std::chrono::seconds(60));
  if (!line) return -1;
  std::smatch m;
  if (!std::regex_search(*line, m, std::regex(":([0-9]+)/"))) return -1;
  if (url) *url = *line;
  return std::stoi(m[1]);
}

acquisition::Observation observation(int index, double u, double v, uint64_t t_ns) {
  acquisition::Observation o;
  o.index = index;
  o.psi_deg = index * 0.5;
  o.phi_deg = -index * 0.25;
  o.u = u;
  o.v = v;
  o.peak = 180;
  o.snr = 90;
  o.size = 3;
  o.exposure_us = 2000;
  o.host_timestamp_ns = t_ns;
  return o;
}

class Serve : public ::testing::Test {
 protected:
  void SetUp() override {
    fs::create_directories(run_ / "report");
    acquisition::Plan plan;
    plan.psi = {-2, 2, 1};
    plan.phi = {-2, 2, 1};
    plan.image_width = 640;
    plan.image_height = 480;
    total_ = static_cast<int>(acquisition::positions(plan).size());
    std::ofstream(run_ / "plan.json") << acquisition::plan_to_json(plan);
    {
      acquisition::JournalWriter journal(run_ / "journal");
      for (int i = 0; i < 4; ++i) journal.append(observation(i, 100 + 10 * i, 200 - 5 * i, 1'000'000'000ull * (i + 1)));
      journal.append(acquisition::JournalNote{"fault", "E-stop pressed: release it, then goniocal run --resume", 5'000'000'000ull});
    }
    figure_ = imageio::encode_png(cv::Mat(8, 12, CV_8UC1, cv::Scalar(77)));
    std::ofstream(run_ / "report" / "residuals.png", std::ios::binary) << figure_;
    std::ofstream(dir_ / "secret.txt") << "not the run's";
    fs::create_symlink(dir_ / "secret.txt", run_ / "report" / "linked.png");
    std::ofstream(run_ / ".RESULT.json.tmpAbC123") << "half-written";
    serve_ = std::make_unique<ChildProcess>(
        std::vector<std::string>{GONIOCAL_EXE, "serve", run_.string(), "--listen", "127.0.0.1:0"});
    port_ = port_of(*serve_, "serve ", &url_);
    ASSERT_GT(port_, 0) << "goniocal serve printed no URL";
    const auto token = serve_->wait_for_line("token ", std::chrono::seconds(5));
    ASSERT_TRUE(token);
    token_ = *token;
  }
  void TearDown() override {
    if (!serve_) return;
    serve_->kill(SIGTERM);
    EXPECT_EQ(serve_->wait(std::chrono::seconds(10)), 0) << "goniocal serve did not stop cleanly on SIGTERM";
  }
  json get(const std::string& target) {
    const auto [status, body] = http(port_, "GET", target);
    EXPECT_EQ(status, 200) << target << ": " << body;
    return json::parse(body);
  }
  TempDir dir_;
  fs::path run_ = dir_ / "night1";
  int total_ = 0;
  std::string figure_, url_, token_;
  std::unique_ptr<ChildProcess> serve_;
  int port_ = 0;
};

TEST_F(Serve, TheApiSaysWhatTheRunDirectoryHolds) {
  const json run = get("/api/run");
  EXPECT_EQ(run["state"], "interrupted");  // no writer holds the journal, no RESULT.json
  EXPECT_EQ(run["done"], 4);
  EXPECT_EQ(run["total"], total_);
  EXPECT_NEAR(run["fraction"].get<double>(), 4.0 / total_, 1e-12);
  EXPECT_EQ(run["faults"], 1);
  EXPECT_EQ(run["notes"].back()["message"], "E-stop pressed: release it, then goniocal run --resume");
  EXPECT_DOUBLE_EQ(run["last"]["u"].get<double>(), 130);
  EXPECT_DOUBLE_EQ(run["last"]["v"].get<double>(), 185);
  EXPECT_NEAR(run["rate_positions_per_s"].get<double>(), 1.0, 1e-9);  // one a second in the journal
  EXPECT_TRUE(run["eta_s"].is_null()) << "no ETA for a run that is not going";
  EXPECT_EQ(run["figures"], json::array({"report/residuals.png"})) << "a symbolic link is no figure";
  EXPECT_EQ(run["plan"]["image_width"], 640);

  const json points = get("/api/observations");
  ASSERT_EQ(points["points"].size(), 4u);
  EXPECT_DOUBLE_EQ(points["points"][2][3].get<double>(), 120);

  const json journal = get("/api/journal?from=1&limit=2");
  EXPECT_EQ(journal["total"], 5);
  ASSERT_EQ(journal["records"].size(), 2u);
  EXPECT_EQ(journal["records"][0]["index"], 1);
  EXPECT_EQ(http(port_, "GET", "/api/journal?limit=0").first, 400);
}

TEST_F(Serve, ARunBeingWrittenIsRunningWithAnEta) {
  acquisition::JournalWriter writer(run_ / "journal");  // holds the journal's lock, as a run does
  const json run = get("/api/run");
  EXPECT_EQ(run["state"], "running");
  ASSERT_TRUE(run["eta_s"].is_number()) << run.dump();
  EXPECT_NEAR(run["eta_s"].get<double>(), total_ - 4, 1e-6);  // the rest at one a second
}

TEST_F(Serve, OnlyThePlainFilesOfTheRunDirectoryAreServed) {
  const auto [status, body] = http(port_, "GET", "/files/report/residuals.png");
  EXPECT_EQ(status, 200);
  EXPECT_EQ(body, figure_);
  EXPECT_EQ(http(port_, "GET", "/files/plan.json").first, 200);
  for (const std::string target :
       {"/files/../secret.txt", "/files/%2e%2e/secret.txt", "/files/report/%2E%2E/%2E%2E/secret.txt",
        "/files/report/linked.png", "/files/.RESULT.json.tmpAbC123", "/files//etc/passwd", "/files/%2Fetc%2Fpasswd",
        "/files/report", "/files/", "/files/report/residuals.png/x", "/files/report%2F..%2F..%2Fsecret.txt"}) {
    const auto [refused, answer] = http(port_, "GET", target);
    EXPECT_GE(refused, 400) << target;
    EXPECT_LT(refused, 500) << target;
    EXPECT_EQ(answer.find("not the run's"), std::string::npos) << target << " served the file outside the run";
    EXPECT_EQ(answer.find("half-written"), std::string::npos) << target;
  }
  // Reads change nothing, and there is nothing to POST to.
  EXPECT_EQ(http(port_, "POST", "/api/run", "Content-Type: application/json\r\nX-Goniocal-Token: " + token_ + "\r\n", "{}").first,
            405);
}

TEST_F(Serve, HeadlessChromiumShowsTheProgressAndTheFault) {
  if (!fs::exists(testing::kChromium)) GTEST_SKIP() << "chromium is not installed (tools/setup)";
  const auto r = testing::headless_dom(url_);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("<span id=\"state\">interrupted</span>"), std::string::npos) << r.out.substr(0, 3000);
  EXPECT_NE(r.out.find("<span id=\"done\">4</span>"), std::string::npos) << r.out.substr(0, 3000);
  EXPECT_NE(r.out.find("<span id=\"total\">" + std::to_string(total_) + "</span>"), std::string::npos);
  EXPECT_NE(r.out.find("<li class=\"fault\">fault: E-stop pressed"), std::string::npos) << r.out.substr(0, 3000);
  EXPECT_NE(r.out.find("<td id=\"last-u\">130.000</td>"), std::string::npos);
  EXPECT_NE(r.out.find("src=\"/files/report/residuals.png?\""), std::string::npos);
  std::ofstream(std::string(GONIOCAL_BINARY_DIR) + "/web_serve_dom.html") << r.out;  // kept as the test's artefact
}

TEST(ServeCommand, ADirectoryThatIsNoRunIsRefused) {
  TempDir dir;
  const auto r = testing::run_command({GONIOCAL_EXE, "serve", dir.path().string(), "--listen", "127.0.0.1:0"});
  EXPECT_EQ(r.exit_code, 3) << r.err;
  EXPECT_NE(r.err.find("is not a run directory"), std::string::npos) << r.err;
  const auto missing = testing::run_command({GONIOCAL_EXE, "serve", (dir / "nothing").string()});
  EXPECT_EQ(missing.exit_code, 3) << missing.err;
}

// The page of a run in progress: the progress it shows advances while the run goes, and a client
// that connects and then sends nothing (stalled) does not hold the run up.
TEST(RunServe, ThePageFollowsARunInProgress) {
  TempDir dir;
  testing::EmulatedRigProcess rig(dir);
  const fs::path run = dir / "run";
  auto args = rig.run_args(run.string());
  for (const std::string a : {"--psi", "-1", "1", "1", "--phi", "-1", "1", "1", "--serve", "127.0.0.1:0"}) args.push_back(a);
  ChildProcess goniocal(args);
  const int port = port_of(goniocal, "serve ");
  ASSERT_GT(port, 0) << "goniocal run --serve printed no URL";
  const int stalled = socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_port = htons(static_cast<uint16_t>(port));
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  ASSERT_EQ(connect(stalled, reinterpret_cast<sockaddr*>(&a), sizeof a), 0);
  ASSERT_EQ(send(stalled, "GET /api/run HTTP/1.1\r\n", 23, MSG_NOSIGNAL), 23);  // and never the rest
  std::vector<int> done_seen;
  std::optional<int> status;
  while (!(status = goniocal.wait(std::chrono::milliseconds(100)))) {
    const auto [code, body] = http(port, "GET", "/api/run");
    if (code != 200) continue;  // the server is stopping at the run's end
    const json j = json::parse(body);
    if (j["state"] == "running") done_seen.push_back(j["done"].get<int>());
  }
  close(stalled);
  EXPECT_EQ(*status, 0);
  ASSERT_FALSE(done_seen.empty()) << "the page never saw the run running";
  EXPECT_LT(done_seen.front(), done_seen.back()) << "the progress shown did not advance";
  const auto journal = acquisition::read_journal(run / "journal");
  EXPECT_GE(journal.observations.size(), 9u);
}

}  // namespace
}  // namespace goniocal
