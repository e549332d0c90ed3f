// `goniocal completion bash`: a bash completion script made from the command-line definition
// itself (every command, subcommand, flag, which flags take a value, and the values of those that
// take one of a set), so it cannot drift from the program. The build writes it, and `--commands`
// lists every command for the manual pages (packaging/man_pages.sh): both come from this tree.
#include <CLI/CLI.hpp>
#include <cstdio>
#include <map>
#include <string>
#include <vector>

#include "cli/commands.h"
#include "cli/style.h"
#include "io/error.h"

namespace goniocal::cli {
namespace {

struct CommandInfo {
  std::string path;         // "" for goniocal itself, else "rig info"
  std::string description;  // the first line of its --help
  std::vector<std::string> subcommands;
  std::vector<std::string> flags;         // every option name, flags and valued alike
  std::vector<std::string> valued;        // the options that take a value
  std::map<std::string, std::string> choices;  // option -> "a b c" for a set of values
  bool positionals = false;
  bool foreign = false;     // its words are another program's (goniocal emulator)
};

bool hidden(const CLI::App* command) { return command->get_group().empty(); }

// "TEXT:{paper,full}" -> "paper full": the values CLI::IsMember accepts, as its type name shows them.
std::string choices_of(const CLI::Option* option) {
  const std::string type = option->get_type_name();
  const size_t open = type.find('{'), close = type.find('}', open == std::string::npos ? 0 : open);
  if (open == std::string::npos || close == std::string::npos) return {};
  std::string words = type.substr(open + 1, close - open - 1);
  for (char& c : words) {
    if (c == ',') c = ' ';
  }
  return words;
}

void collect(const CLI::App& command, const std::string& path, std::vector<CommandInfo>& out) {
  CommandInfo info;
  info.path = path;
  info.description = command.get_description();
  info.foreign = command.get_prefix_command() && command.get_help_ptr() == nullptr;
  // -q/-v are the top level's, accepted after any command (fallthrough): offer them everywhere.
  std::vector<const CLI::App*> levels = {&command};
  for (const CLI::App* parent = command.get_parent(); parent != nullptr; parent = parent->get_parent()) {
    levels.push_back(parent);
  }
  for (const CLI::App* level : levels) {
    if (info.foreign) break;
    for (const CLI::Option* option : level->get_options()) {
      if (option->get_positional() && option->get_lnames().empty() && option->get_snames().empty()) {
        if (level == &command) info.positionals = true;
        continue;
      }
      const std::vector<std::string>& long_names = option->get_lnames();
      const bool verbosity = !long_names.empty() && (long_names[0] == "quiet" || long_names[0] == "verbose");
      if (level != &command && !verbosity) continue;
      if (option->get_group().empty()) continue;  // hidden options are not offered
      std::vector<std::string> names;
      for (const std::string& n : option->get_lnames()) names.push_back("--" + n);
      for (const std::string& n : option->get_snames()) names.push_back("-" + n);
      const bool takes_value = option->get_type_size_max() > 0 && option->get_items_expected_max() > 0;
      const std::string values = choices_of(option);
      for (const std::string& n : names) {
        info.flags.push_back(n);
        if (takes_value) info.valued.push_back(n);
        if (takes_value && !values.empty()) info.choices[n] = values;
      }
    }
  }
  std::vector<const CLI::App*> subs = command.get_subcommands([](const CLI::App*) { return true; });
  for (const CLI::App* sub : subs) {
    if (!hidden(sub)) info.subcommands.push_back(sub->get_name());
  }
  out.push_back(info);
  for (const CLI::App* sub : subs) {
    if (!hidden(sub)) collect(*sub, path.empty() ? sub->get_name() : path + " " + sub->get_name(), out);
  }
}

std::string joined(const std::vector<std::string>& words) {
  std::string text;
  for (const std::string& w : words) text += (text.empty() ? "" : " ") + w;
  return text;
}

// bash: $'...'-free single quotes, for the generated arrays.
std::string quoted(const std::string& text) {
  std::string q = "'";
  for (char c : text) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

// The arrays' key of a command: "goniocal", "goniocal rig info" (bash refuses an empty key).
std::string key(const CommandInfo& c) { return c.path.empty() ? "goniocal" : "goniocal " + c.path; }

std::string bash_script(const std::vector<CommandInfo>& commands) {
  std::string s =
      "# bash completion for goniocal " GONIOCAL_VERSION
      ", written by `goniocal completion bash` from its command-line definition\n"
      "# (host/cli); do not edit. Install as /usr/share/bash-completion/completions/goniocal\n"
      "# or source it from ~/.bashrc.\n\n";
  s += "declare -gA _goniocal_subcommands=(\n";
  for (const CommandInfo& c : commands) s += "  [" + quoted(key(c)) + "]=" + quoted(joined(c.subcommands)) + "\n";
  s += ")\ndeclare -gA _goniocal_flags=(\n";
  for (const CommandInfo& c : commands) s += "  [" + quoted(key(c)) + "]=" + quoted(joined(c.flags)) + "\n";
  s += ")\ndeclare -gA _goniocal_valued=(\n";
  for (const CommandInfo& c : commands) s += "  [" + quoted(key(c)) + "]=" + quoted(" " + joined(c.valued) + " ") + "\n";
  s += ")\ndeclare -gA _goniocal_choices=(\n";
  for (const CommandInfo& c : commands) {
    for (const auto& [flag, values] : c.choices) s += "  [" + quoted(key(c) + "|" + flag) + "]=" + quoted(values) + "\n";
  }
  s += ")\ndeclare -gA _goniocal_positionals=(\n";
  for (const CommandInfo& c : commands) {
    if (c.positionals) s += "  [" + quoted(key(c)) + "]=1\n";
  }
  s += ")\ndeclare -gA _goniocal_foreign=(\n";
  for (const CommandInfo& c : commands) {
    if (c.foreign) s += "  [" + quoted(key(c)) + "]=1\n";
  }
  s += R"()

_goniocal() {
  local cur="${COMP_WORDS[COMP_CWORD]}" prev="" path=goniocal word i
  ((COMP_CWORD > 0)) && prev="${COMP_WORDS[COMP_CWORD - 1]}"
  # The command typed so far: words that name a subcommand of the path before them; a valued
  # flag's argument is skipped.
  for ((i = 1; i < COMP_CWORD; i++)); do
    word="${COMP_WORDS[i]}"
    [[ -n "${_goniocal_foreign[$path]:-}" ]] && break
    if [[ "$word" == -* ]]; then
      [[ "$word" != *=* && "${_goniocal_valued[$path]}" == *" $word "* ]] && ((i++))
      continue
    fi
    if [[ " ${_goniocal_subcommands[$path]} " == *" $word "* ]]; then
      path="$path $word"
    fi
  done
  COMPREPLY=()
  if [[ -n "${_goniocal_foreign[$path]:-}" ]]; then
    COMPREPLY=($(compgen -f -- "$cur"))
    return 0
  fi
  if [[ "$cur" == --*=* ]]; then  # --flag=VALUE
    prev="${cur%%=*}"
    cur="${cur#*=}"
  fi
  if [[ "$prev" == -* && "${_goniocal_valued[$path]}" == *" $prev "* ]]; then
    local values="${_goniocal_choices[$path|$prev]:-}"
    if [[ -n "$values" ]]; then
      COMPREPLY=($(compgen -W "$values" -- "$cur"))
    else
      compopt -o filenames 2>/dev/null
      COMPREPLY=($(compgen -f -- "$cur"))
    fi
    return 0
  fi
  if [[ "$cur" == -* ]]; then
    COMPREPLY=($(compgen -W "${_goniocal_flags[$path]}" -- "$cur"))
    return 0
  fi
  COMPREPLY=($(compgen -W "${_goniocal_subcommands[$path]}" -- "$cur"))
  if [[ -n "${_goniocal_positionals[$path]:-}" ]]; then
    compopt -o filenames 2>/dev/null
    COMPREPLY+=($(compgen -f -- "$cur"))
  fi
  return 0
}
complete -F _goniocal goniocal
)";
  return s;
}

}  // namespace

void add_completion_command(CLI::App& app, int& exit_code) {
  auto shell = std::make_shared<std::string>();
  auto list_commands = std::make_shared<bool>(false);
  auto* cmd = app.add_subcommand("completion", "Print the shell completion script for goniocal (bash)");
  cmd->add_option("shell", *shell, "The shell")->check(CLI::IsMember({"bash"}));
  cmd->add_flag("--commands", *list_commands, "List every command ('goniocal rig info') and its description, tab-separated, instead (for the manual pages)");
  examples(cmd, {"goniocal completion bash > ~/.local/share/bash-completion/completions/goniocal",
                 "source <(goniocal completion bash)       # in this shell only",
                 "goniocal completion --commands          # every command and what it does"});
  cmd->callback([&app, shell, list_commands, &exit_code] {
    std::vector<CommandInfo> commands;
    collect(app, "", commands);
    if (*list_commands) {
      for (const CommandInfo& c : commands) {
        if (!c.foreign) std::printf("%s\t%s\n", key(c).c_str(), c.description.c_str());
      }
    } else if (*shell == "bash") {
      std::fputs(bash_script(commands).c_str(), stdout);
    } else {
      throw Error(ErrorKind::usage, "name the shell (bash), or give --commands");
    }
    exit_code = 0;
  });
}

}  // namespace goniocal::cli
