// The `goniocal` command line: a thin front end over the host library.
#include <CLI/CLI.hpp>

#include "cli/commands.h"
#include "cli/style.h"

int main(int argc, char** argv) {
  CLI::App app{"goniocal: metrology-grade camera calibration on a two-axis rotary table"};
  goniocal::cli::configure_app(app);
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
  goniocal::cli::add_completion_command(app, exit_code);
  goniocal::cli::finish_app(app);
  return goniocal::cli::run_app(app, argc, argv, exit_code);
}
