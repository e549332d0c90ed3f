// What every `goniocal` command shares on its command line, in one place: examples under
// --help, defaults shown one way (CLI11's `--flag TYPE=DEFAULT`, never in the prose), -q/-v,
// numbers checked at the flag (finite, in range, naming the flag), `-o -` for stdout, and the
// one `goniocal: error: ...` format with the documented exit codes. Include it only from
// host/cli/*.cpp (it brings CLI11).
#pragma once

#include <CLI/CLI.hpp>
#include <initializer_list>
#include <string>
#include <string_view>

namespace goniocal::cli {

// "Examples:" and these command lines (each may end with "  # what it does") under --help.
CLI::App* examples(CLI::App* command, std::initializer_list<std::string_view> lines);

// Shows a default that is not the option's initial value (computed or a rule) as "=TEXT".
CLI::Option* shown_default(CLI::Option* option, const std::string& text);

// Numbers a flag accepts: finite and > 0, finite and >= 0, finite in [low, high]. A refused
// value is a usage error (exit 2) that names the flag.
CLI::Validator positive();
CLI::Validator non_negative();
CLI::Validator within(double low, double high);

// `-o -`: the output goes to stdout. write_output writes a file atomically or, for "-",
// stdout; refuse_stdout is for the commands whose output is not one document.
bool is_stdout(const std::string& path);
void write_output(const std::string& path, std::string_view contents);
void refuse_stdout(const std::string& path, const std::string& flag, const std::string& why);

// The top-level app before any command is added: name `goniocal`, -q/--quiet and
// -v/--verbose accepted by every command.
void configure_app(CLI::App& app);
// After every command is added: the top level's examples.
void finish_app(CLI::App& app);

// Parses argv and runs the command; returns the exit code: `exit_code` as the command set
// it, 0 for --help, or the documented code of the error (printed as one line
// `goniocal: error: ...`; a mistyped command gets the nearest one suggested).
int run_app(CLI::App& app, int argc, char** argv, const int& exit_code);

// The subcommand of `command` nearest to `word` by edit distance, or "" when none is close.
std::string nearest_subcommand(const CLI::App& command, const std::string& word);

// An error message as goniocal prints it: one line, without library tags such as
// "[json.exception.parse_error.101] ".
std::string one_line(std::string message);

}  // namespace goniocal::cli
