#include "cli/style.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <regex>
#include <vector>

#include "io/atomic_file.h"
#include "io/error.h"
#include "io/verbosity.h"

namespace goniocal::cli {
namespace {

// A number as a person reads it in a message: "1e+300", not three hundred digits.
std::string brief(const std::string& text) { return text.size() > 24 ? text.substr(0, 20) + "..." : text; }

CLI::Validator number_check(const std::string& name, const std::string& rule, double low, double high, bool open_low) {
  return CLI::Validator(
      [=](std::string& text) -> std::string {
        double value = 0;
        if (!CLI::detail::lexical_cast(text, value)) return "'" + brief(text) + "' is not a number";
        if (!std::isfinite(value)) return "'" + brief(text) + "' is not finite; " + rule;
        if ((open_low ? !(value > low) : !(value >= low)) || !(value <= high)) return "'" + brief(text) + "': " + rule;
        return {};
      },
      "", name);
}

size_t edit_distance(const std::string& a, const std::string& b) {
  std::vector<size_t> row(b.size() + 1);
  for (size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (size_t i = 1; i <= a.size(); ++i) {
    size_t diagonal = row[0];
    row[0] = i;
    for (size_t j = 1; j <= b.size(); ++j) {
      const size_t up = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diagonal + (a[i - 1] == b[j - 1] ? 0 : 1)});
      // A swap of two neighbours ("slove") counts as one edit, as a person makes it.
      if (i > 1 && j > 1 && a[i - 1] == b[j - 2] && a[i - 2] == b[j - 1]) row[j] = std::min(row[j], diagonal);
      diagonal = up;
    }
  }
  return row[b.size()];
}

// The command the user typed (e.g. "goniocal rig move") and, when the first unknown word sits
// where a subcommand belongs, the nearest subcommand's name.
struct Typed {
  std::string path = "goniocal";
  std::string suggestion;
  std::string unknown;
};

Typed what_was_typed(const CLI::App& app, int argc, char** argv) {
  Typed typed;
  const CLI::App* current = &app;
  for (int i = 1; i < argc; ++i) {
    const std::string word = argv[i];
    if (word.empty() || word[0] == '-') continue;
    const auto subs = current->get_subcommands([](const CLI::App*) { return true; });
    const auto found = std::find_if(subs.begin(), subs.end(), [&](const CLI::App* s) { return s->get_name() == word; });
    if (found != subs.end()) {
      current = *found;
      typed.path += " " + word;
      continue;
    }
    const bool takes_positionals = !current->get_options([](const CLI::Option* o) { return o->get_positional(); }).empty();
    if (!subs.empty() && !takes_positionals) {
      typed.unknown = word;
      typed.suggestion = nearest_subcommand(*current, word);
    }
    break;
  }
  return typed;
}

}  // namespace

CLI::App* examples(CLI::App* command, std::initializer_list<std::string_view> lines) {
  std::string text = "Examples:";
  for (std::string_view line : lines) text += "\n  " + std::string(line);
  command->footer(text + "\n");
  return command;
}

CLI::Option* shown_default(CLI::Option* option, const std::string& text) { return option->default_str(text); }

CLI::Validator positive() { return number_check("POSITIVE", "must be finite and above 0", 0, HUGE_VAL, true); }
CLI::Validator non_negative() { return number_check("NON-NEGATIVE", "must be finite and 0 or more", 0, HUGE_VAL, false); }
CLI::Validator within(double low, double high) {
  char rule[96];
  std::snprintf(rule, sizeof rule, "must be finite, from %g to %g", low, high);
  char name[64];
  std::snprintf(name, sizeof name, "%g..%g", low, high);
  return number_check(name, rule, low, high, false);
}

bool is_stdout(const std::string& path) { return path == "-"; }

void write_output(const std::string& path, std::string_view contents) {
  if (!is_stdout(path)) {
    io::write_file_atomically(path, contents);
    return;
  }
  if (std::fwrite(contents.data(), 1, contents.size(), stdout) != contents.size() || std::fflush(stdout) != 0)
    throw Error(ErrorKind::io, "stdout could not be written");
}

void refuse_stdout(const std::string& path, const std::string& flag, const std::string& why) {
  if (is_stdout(path)) throw Error(ErrorKind::usage, flag + " -: " + why + "; give a file name");
}

void configure_app(CLI::App& app) {
  app.name("goniocal");
  app.fallthrough();  // inherited by every command: -q and -v may come anywhere
  app.add_flag_function(
      "-q,--quiet", [](int64_t) { io::set_verbosity(io::Verbosity::quiet); },
      "Say nothing on stderr but errors (no progress, notes or warnings)");
  app.add_flag_function(
      "-v,--verbose", [](int64_t) { io::set_verbosity(io::Verbosity::verbose); },
      "Also say what is read, written and decided");
}

void finish_app(CLI::App& app) {
  examples(&app, {"goniocal simulate -o obs.csv --truth truth.json   # observations with a known answer",
                  "goniocal solve obs.csv --image-size 2048x2048 --pixel-pitch-um 5.5 --focal-mm 25 -o RESULT.json",
                  "goniocal COMMAND --help                           # every command's options and examples"});
}

std::string nearest_subcommand(const CLI::App& command, const std::string& word) {
  std::string best;
  size_t best_distance = 0;
  for (const CLI::App* sub : command.get_subcommands([](const CLI::App*) { return true; })) {
    const std::string& name = sub->get_name();
    if (name.empty() || sub->get_group().empty()) continue;  // hidden commands are not suggested
    const size_t d = edit_distance(word, name);
    if (best.empty() || d < best_distance) best = name, best_distance = d;
  }
  const size_t limit = std::max<size_t>(2, word.size() / 3);
  return !best.empty() && best_distance <= limit ? best : std::string();
}

std::string one_line(std::string message) {
  static const std::regex tag(R"(\[json\.exception\.[a-z_]+\.[0-9]+\] )");
  message = std::regex_replace(message, tag, "");
  std::replace(message.begin(), message.end(), '\n', ' ');
  return message;
}

int run_app(CLI::App& app, int argc, char** argv, const int& exit_code) {
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    if (e.get_exit_code() == 0) return app.exit(e);
    const Typed typed = what_was_typed(app, argc, argv);
    std::string text = one_line(e.what());
    if (!typed.unknown.empty()) {
      text = "'" + typed.unknown + "' is not a command of " + typed.path;
      if (!typed.suggestion.empty()) text += "; did you mean '" + typed.path + " " + typed.suggestion + "'?";
    }
    std::fprintf(stderr, "goniocal: error: %s\n(see '%s --help')\n", text.c_str(), typed.path.c_str());
    return static_cast<int>(ErrorKind::usage);
  } catch (const Error& e) {
    std::fprintf(stderr, "goniocal: error: %s\n", one_line(e.what()).c_str());
    return e.exit_code();
  } catch (const std::exception& e) {
    std::fprintf(stderr, "goniocal: internal error: %s\n", one_line(e.what()).c_str());
    return static_cast<int>(ErrorKind::internal);
  }
  return exit_code;
}

}  // namespace goniocal::cli
