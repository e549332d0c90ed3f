// `goniocal run`: the unattended calibration, and its dry run.
#include <CLI/CLI.hpp>
#include <cmath>
#include <cstdio>
#include <memory>

#include "acquisition/plan.h"
#include "acquisition/run.h"
#include "calib/result.h"
#include "cli/commands.h"
#include "cli/style.h"
#include "io/error.h"
#include "model/camera_model.h"
#include "transport/transport.h"
#include "web/run_view.h"
#include "web/server.h"

namespace goniocal::cli {
namespace {

struct RunCommandOptions {
  std::string plan_file;
  acquisition::RunOptions run;
  std::string directory;
  std::string resume_directory;  // --resume DIR (or --resume with --dir DIR)
  bool resume_given = false;
  std::string truth;
  bool dry_run = false;
  bool no_progress = false;
  std::vector<double> psi, phi;  // from:to:step overrides
  std::string serve, token;      // --serve HOST:PORT: the run's page (host/web/run_view.h)
};

acquisition::AxisRange range_from(const std::vector<double>& v, const char* name) {
  if (v.size() != 3) throw Error(ErrorKind::usage, std::string("--") + name + " takes FROM TO STEP in degrees");
  acquisition::AxisRange r{v[0], v[1], v[2]};
  if (!(r.step_deg > 0) || r.to_deg < r.from_deg) {
    throw Error(ErrorKind::usage, std::string("--") + name + ": need FROM <= TO and STEP > 0");
  }
  return r;
}

// Ours next to the emulator's ground truth, with how many sigmas apart each parameter is.
void print_against_truth(std::FILE* out, const calib::CalibrationResult& ours, const calib::CalibrationResult& truth) {
  std::fprintf(out, "%-4s %16s %12s %16s %8s\n", "", "calibrated", "sigma", "ground truth", "|d|/sig");
  for (int i = 0; i < model::kIntrinsicCount; ++i) {
    const auto k = static_cast<size_t>(i);
    const double sigma = ours.std[k];
    const double d = ours.intrinsics[k] - truth.intrinsics[k];
    std::fprintf(out, "%-4s %16.6g %12.3g %16.6g %8s\n", std::string(model::kIntrinsicNames[k]).c_str(), ours.intrinsics[k],
                sigma, truth.intrinsics[k],
                std::isfinite(sigma) && sigma > 0 ? std::to_string(std::abs(d) / sigma).substr(0, 5).c_str() : "held");
  }
  std::fprintf(out, "rms %.4f px (u) %.4f px (v), %zu observations, model %s\n", ours.rms_u_px, ours.rms_v_px,
              ours.n_observations, ours.model.c_str());
}

// Returns the exit code: 0, or acquisition::kExitStoppedOnRequest.
int run(RunCommandOptions& o) {
  namespace fs = std::filesystem;
  acquisition::Plan plan;
  if (o.resume_given) {
    if (!o.resume_directory.empty()) {
      if (!o.directory.empty() && fs::path(o.directory) != fs::path(o.resume_directory)) {
        throw Error(ErrorKind::usage, "--resume " + o.resume_directory + " and --dir " + o.directory + " name different runs");
      }
      o.directory = o.resume_directory;
    }
    if (o.directory.empty()) throw Error(ErrorKind::usage, "--resume needs the run directory: goniocal run --resume DIR");
    o.run.resume = true;
  }
  if (o.run.resume) {
    // The positions are numbered by the plan: a resumed run must enumerate exactly the first's.
    if (!o.plan_file.empty() || !o.psi.empty() || !o.phi.empty()) {
      throw Error(ErrorKind::usage, "a resumed run keeps its plan (" + (fs::path(o.directory) / "plan.json").string() +
                                        "): leave out the plan file, --psi and --phi");
    }
    plan = acquisition::load_plan((fs::path(o.directory) / "plan.json").string());
  } else if (!o.plan_file.empty()) {
    plan = acquisition::load_plan(o.plan_file);
  }
  if (!o.psi.empty()) plan.psi = range_from(o.psi, "psi");
  if (!o.phi.empty()) plan.phi = range_from(o.phi, "phi");
  if (o.dry_run) {
    std::printf("%s", acquisition::describe_plan(plan).c_str());
    return 0;
  }
  if (o.directory.empty()) throw Error(ErrorKind::usage, "--dir DIR is required for a run");
  if (o.run.port.empty() || o.run.camera.empty()) throw Error(ErrorKind::usage, "--port and --camera are required for a run");
  o.run.port = transport::resolve_port(o.run.port);  // --port auto: the one rig's /dev/goniocal-rig-SERIAL
  o.run.directory = o.directory;
  o.run.progress = !o.no_progress;
  std::FILE* out = o.run.log_json == "-" ? stderr : stdout;  // stdout carries the events then
  std::fprintf(out, "%s", acquisition::describe_plan(plan).c_str());
  // The page reads the run directory on the server's threads; the run never waits on it.
  std::unique_ptr<web::RunView> view;
  std::unique_ptr<web::Server> server;
  if (!o.serve.empty()) {
    view = std::make_unique<web::RunView>(o.directory);
    server = std::make_unique<web::Server>(web::server_options(o.serve, o.token));
    view->serve(*server);
    server->start();
    std::fprintf(out, "serve %s\ntoken %s\n", server->url().c_str(), server->options().token.c_str());
    std::fflush(out);
  }
  const acquisition::RunSummary summary = acquisition::run_calibration(plan, o.run);
  if (server) server->stop();
  if (!summary.stopped_on_request.empty()) {
    std::fprintf(stderr, "goniocal: %s\n", summary.stopped_on_request.c_str());
    return acquisition::kExitStoppedOnRequest;
  }
  std::fprintf(out, "run: %zu positions, %zu measured now, %zu kept from the journal, %zu retries; max zero drift %.3f px\n",
              summary.positions_planned, summary.positions_measured, summary.positions_kept, summary.attempts_redone,
              summary.max_drift_px);
  std::fprintf(out, "result: %s\n", summary.result.string().c_str());
  const calib::CalibrationResult ours = calib::read_result_json(summary.result);
  if (!o.truth.empty()) print_against_truth(out, ours, calib::read_result_json(o.truth));
  return 0;
}

}  // namespace

void add_run_commands(CLI::App& app, int& exit_code) {
  auto o = std::make_shared<RunCommandOptions>();
  auto* cmd = app.add_subcommand("run", "Run (or resume) an unattended rotary-table calibration");
  shown_default(cmd->add_option("plan", o->plan_file, "Plan file (JSON)")->check(CLI::ExistingFile),
                "the published 25x25 grid");
  cmd->add_option("--dir", o->directory, "Run directory (plan, journal, results)");
  CLI::Option* resume =
      cmd->add_option("--resume", o->resume_directory,
                      "Continue the run in DIR (or in --dir) from its journal, with the plan it was started with")
          ->expected(0, 1)
          ->type_name("[DIR]");
  cmd->add_option("--port", o->run.port, "Rig controller: serial device, pty path, tcp://HOST:PORT, or auto (the one /dev/goniocal-rig-SERIAL)");
  cmd->add_option("--camera", o->run.camera, "Camera: aravis:ID, v4l2:/dev/videoN or replay:DIR");
  cmd->add_option("--trigger-line", o->run.trigger_line, "Camera input wired to the rig's trigger output")
      ->capture_default_str()
      ->check(CLI::Range(0, 7));
  cmd->add_option("--roi", o->run.roi_size, "Camera-side ROI around the predicted spot, pixels (0: full frame)")
      ->capture_default_str()
      ->check(CLI::Range(0, 65535));
  cmd->add_option("--psi", o->psi, "Outer axis FROM TO STEP, degrees")->expected(3);
  cmd->add_option("--phi", o->phi, "Inner axis FROM TO STEP, degrees")->expected(3);
  cmd->add_option("--on-pass", o->run.on_pass, "Shell command before each pass ({point} = its LED id), e.g. to switch LEDs");
  cmd->add_option("--truth", o->truth, "Ground-truth RESULT.json (the emulator's) to print beside the calibration")
      ->check(CLI::ExistingFile);
  cmd->add_flag("--dry-run", o->dry_run, "Print the plan and its duration estimate, move nothing");
  cmd->add_flag("--no-progress", o->no_progress, "No progress bar");
  cmd->add_option("--log-json", o->run.log_json,
                  "Append the run's events (start, pass, position, retry, fault, end) to FILE, one JSON object "
                  "per line (docs/run-events.md); - writes them to stdout and the rest to stderr")
      ->type_name("FILE");
  cmd->add_option("--serve", o->serve, "Serve the run's page (progress, ETA, spot map, faults) on HOST:PORT while it "
                                      "runs, as goniocal serve does (docs/web.md)")
      ->type_name("HOST:PORT");
  cmd->add_option("--token", o->token, "with --serve: the token a non-loopback page must carry")->envname("GONIOCAL_WEB_TOKEN");
  examples(cmd, {"goniocal run plan.json --dry-run                 # positions and duration, moves nothing",
                 "goniocal run --dir night1 --port /dev/ttyUSB0 --camera aravis:CAM-SERIAL",
                 "goniocal run --resume night1 --port /dev/ttyUSB0 --camera aravis:CAM-SERIAL",
                 "goniocal run --resume night1 --port auto --camera aravis:CAM-SERIAL   # the one rig plugged in",
                 "goniocal run --dir night1 --port auto --camera aravis:CAM-SERIAL --serve 127.0.0.1:8080   # watch it in a browser",
                 "goniocal run --dir night1 --port auto --camera aravis:CAM-SERIAL --log-json - | jq -c 'select(.event != \"position\")'"});
  cmd->callback([o, resume, &exit_code] {
    o->resume_given = resume->count() > 0;
    exit_code = run(*o);
  });
}

}  // namespace goniocal::cli
