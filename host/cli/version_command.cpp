#include <CLI/CLI.hpp>
#include <cstdio>

#include "cli/commands.h"

namespace goniocal::cli {

void add_version_command(CLI::App& app, int& exit_code) {
  auto* cmd = app.add_subcommand("version", "Print the host's version");
  cmd->callback([&exit_code] {
    std::printf("goniocal %s\n", GONIOCAL_VERSION);
    exit_code = 0;
  });
}

}  // namespace goniocal::cli
