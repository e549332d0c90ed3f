#include <CLI/CLI.hpp>
#include <cstdio>

#include "cli/commands.h"
#include "cli/style.h"

namespace goniocal::cli {

void add_version_command(CLI::App& app, int& exit_code) {
  auto* cmd = app.add_subcommand("version", "Print the host's version");
  examples(cmd, {"goniocal version", "goniocal --version"});
  cmd->callback([&exit_code] {
    std::printf("goniocal %s\n", GONIOCAL_VERSION);
    exit_code = 0;
  });
}

}  // namespace goniocal::cli
