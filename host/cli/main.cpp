// The `goniocal` command line: a thin front end over the host library.
#include <CLI/CLI.hpp>
#include <cstdio>
#include <exception>

#include "cli/commands.h"
#include "io/error.h"

int main(int argc, char** argv) {
  CLI::App app{"goniocal: metrology-grade camera calibration on a two-axis rotary table"};
  app.require_subcommand(1);
  app.set_version_flag("--version", GONIOCAL_VERSION);
  int exit_code = 0;
  goniocal::cli::add_version_command(app, exit_code);
  goniocal::cli::add_rig_commands(app, exit_code);
  goniocal::cli::add_rig_control_commands(app, exit_code);
  goniocal::cli::add_chessboard_commands(app, exit_code);
  goniocal::cli::add_solve_commands(app, exit_code);
  goniocal::cli::add_camera_commands(app, exit_code);
  goniocal::cli::add_flash_commands(app, exit_code);
  goniocal::cli::add_run_commands(app, exit_code);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    int code = app.exit(e);
    // CLI11 exits 0 for --help/--version; every real parse error is a usage error.
    return code == 0 ? 0 : static_cast<int>(goniocal::ErrorKind::usage);
  } catch (const goniocal::Error& e) {
    std::fprintf(stderr, "goniocal: error: %s\n", e.what());
    return e.exit_code();
  } catch (const std::exception& e) {
    std::fprintf(stderr, "goniocal: internal error: %s\n", e.what());
    return static_cast<int>(goniocal::ErrorKind::internal);
  }
  return exit_code;
}
