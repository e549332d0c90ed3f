// `goniocal --version` and `goniocal version [--json]`: the version, the git commit and build date
// of this build, and the versions of the libraries it was compiled against.
#include <CLI/CLI.hpp>
#include <cstdio>
#include <nlohmann/json.hpp>

#include "cli/commands.h"
#include "cli/style.h"
#include "io/provenance.h"

namespace goniocal::cli {

std::string version_text(bool json) {
  const io::BuildInfo& b = io::build_info();
  if (json) {
    nlohmann::ordered_json j;
    j["version"] = b.version;
    j["git_commit"] = b.git_commit;
    j["build_date"] = b.build_date;
    nlohmann::ordered_json libraries = nlohmann::ordered_json::object();
    for (const auto& [name, version] : b.libraries) libraries[name] = version;
    j["libraries"] = libraries;
    return j.dump(2) + "\n";
  }
  std::string text = "goniocal " + b.version + "\ngit commit " + b.git_commit + "\nbuilt " + b.build_date + "\n";
  for (const auto& [name, version] : b.libraries) text += name + " " + version + "\n";
  return text;
}

void add_version_command(CLI::App& app, int& exit_code) {
  app.set_version_flag("--version", [] {
    std::string text = version_text(false);
    text.pop_back();  // CLI11 adds the newline
    return text;
  }, "Print the version, git commit, build date and library versions (goniocal version --json: as JSON)");
  auto* cmd = app.add_subcommand("version", "Print the version, git commit, build date and library versions");
  auto json = std::make_shared<bool>(false);
  examples(cmd, {"goniocal version", "goniocal version --json", "goniocal --version --json"});
  cmd->add_flag("--json", *json, "print JSON: version, git_commit, build_date, libraries{name: version}");
  cmd->callback([json, &exit_code] {
    std::fputs(version_text(*json).c_str(), stdout);
    exit_code = 0;
  });
}

}  // namespace goniocal::cli
