// `goniocal live` (the live aim view) and `goniocal serve RUN_DIR` (a run in the browser), issue 18.
// The CLI only wires host/web.
#include <CLI/CLI.hpp>
#include <csignal>
#include <filesystem>
#include <cstdio>
#include <memory>
#include <pthread.h>
#include <string>

#include "camera/camera.h"
#include "cli/commands.h"
#include "cli/style.h"
#include "io/error.h"
#include "vision/spot.h"
#include "web/live_view.h"
#include "web/run_view.h"
#include "web/server.h"

namespace goniocal::cli {
namespace {

// SIGINT and SIGTERM, blocked in this thread before any other starts (they inherit the block),
// so that wait_for_stop() receives them.
sigset_t block_stop_signals() {
  sigset_t signals;
  sigemptyset(&signals);
  sigaddset(&signals, SIGINT);
  sigaddset(&signals, SIGTERM);
  pthread_sigmask(SIG_BLOCK, &signals, nullptr);
  return signals;
}

int wait_for_stop(const sigset_t& signals) {
  int signal = 0;
  sigwait(&signals, &signal);
  return signal;
}

void add_token_option(CLI::App* cmd, std::string& token) {
  cmd->add_option("--token", token, "the token POSTs (and, off loopback, every request) must carry; 16+ "
                                    "letters, digits, - or _")
      ->envname("GONIOCAL_WEB_TOKEN");
  shown_default(cmd->get_option("--token"), "random, printed at start");
}

void add_serve_command(CLI::App& app, int& exit_code) {
  struct Options {
    std::string directory, listen = "127.0.0.1:8080", token;
  };
  auto opts = std::make_shared<Options>();
  auto* cmd = app.add_subcommand("serve", "Serve a run directory in the browser: progress, the spot map, notes and "
                                          "faults, the report's figures, the journal (read-only)");
  cmd->add_option("RUN_DIR", opts->directory, "the run directory (goniocal run --dir), finished, interrupted or running")
      ->required();
  cmd->add_option("--listen", opts->listen, "HOST:PORT to serve on (port 0: any free one); any non-loopback address "
                                            "needs the token")->capture_default_str();
  add_token_option(cmd, opts->token);
  examples(cmd, {"goniocal serve night1   # then open http://127.0.0.1:8080/",
                 "goniocal serve night1 --listen 0.0.0.0:8080   # from the office, with the printed token"});
  cmd->callback([opts, &exit_code] {
    namespace fs = std::filesystem;
    const fs::path dir = opts->directory;
    if (!fs::is_directory(dir)) throw Error(ErrorKind::bad_input, "'" + dir.string() + "' is not a directory");
    if (!fs::exists(dir / "journal") && !fs::exists(dir / "plan.json"))
      throw Error(ErrorKind::bad_input, "'" + dir.string() + "' is not a run directory: it holds neither a journal nor a plan.json");
    web::ServerOptions server_options = web::server_options(opts->listen, opts->token);
    const sigset_t signals = block_stop_signals();
    web::RunView view(dir);
    web::Server server(server_options);
    view.serve(server);
    server.start();
    std::printf("serve %s\n", server.url().c_str());
    std::printf("token %s\n", server.options().token.c_str());
    std::fflush(stdout);
    const int signal = wait_for_stop(signals);
    server.stop();
    std::fprintf(stderr, "serve: stopped by signal %d\n", signal);
    exit_code = 0;
  });
}

void add_live_command(CLI::App& app, int& exit_code) {
  struct Options {
    std::string camera, listen = "127.0.0.1:8080", token;
    double exposure_us = 0, gain_db = 0;
    std::string estimator = vision::to_string(vision::SpotOptions{}.estimator);
    double min_snr = vision::SpotOptions{}.min_snr;
  };
  auto opts = std::make_shared<Options>();
  auto* cmd = app.add_subcommand("live", "Serve a live aim view of a camera in the browser: the frame, a full-resolution "
                                         "zoom around the spot, its numbers and trend, exposure and gain");
  cmd->add_option("--camera", opts->camera, "aravis:NAME, v4l2:/dev/videoN or replay:PATH")->required();
  cmd->add_option("--listen", opts->listen, "HOST:PORT to serve on (port 0: any free one); any non-loopback address "
                                            "needs the token")->capture_default_str();
  add_token_option(cmd, opts->token);
  auto* exposure = cmd->add_option("--exposure-us", opts->exposure_us, "set the exposure first")->check(positive());
  auto* gain = cmd->add_option("--gain-db", opts->gain_db, "set the gain first")->check(non_negative());
  cmd->add_option("--estimator", opts->estimator, "centroid, iwc or gaussian")
      ->capture_default_str()
      ->check(CLI::IsMember({"centroid", "iwc", "gaussian"}));
  cmd->add_option("--min-snr", opts->min_snr, "smallest peak/noise accepted as a spot")->capture_default_str()->check(positive());
  examples(cmd, {"goniocal live --camera aravis:CAM-SERIAL   # then open http://127.0.0.1:8080/",
                 "goniocal live --camera aravis:CAM-SERIAL --listen 0.0.0.0:8080   # from the office, with the token",
                 "goniocal live --camera replay:night1/frames --listen 127.0.0.1:0"});
  cmd->callback([opts, exposure, gain, &exit_code] {
    web::ServerOptions server_options = web::server_options(opts->listen, opts->token);
    camera::CameraConfig config;
    if (*exposure) config.exposure_us = opts->exposure_us;
    if (*gain) config.gain_db = opts->gain_db;
    config.buffer_count = 4;
    std::unique_ptr<camera::Camera> camera = camera::open_camera(opts->camera);
    camera->configure(config);
    web::LiveOptions live_options;
    live_options.spot.estimator = vision::spot_estimator_from_string(opts->estimator);
    live_options.spot.min_snr = opts->min_snr;
    const sigset_t signals = block_stop_signals();
    web::LiveView live(std::move(camera), live_options);
    web::Server server(server_options);
    live.serve(server);
    server.start();
    live.start();
    std::printf("live %s\n", server.url().c_str());
    std::printf("token %s\n", server.options().token.c_str());
    std::fflush(stdout);
    const int signal = wait_for_stop(signals);
    server.stop();
    live.stop();
    std::fprintf(stderr, "live: stopped by signal %d after %llu frames\n", signal,
                 static_cast<unsigned long long>(live.frames()));
    exit_code = 0;
  });
}

}  // namespace

void add_web_commands(CLI::App& app, int& exit_code) {
  add_live_command(app, exit_code);
  add_serve_command(app, exit_code);
}

}  // namespace goniocal::cli
