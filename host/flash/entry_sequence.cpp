#include "flash/entry_sequence.h"

#include <sstream>
#include <thread>

#include "io/error.h"

namespace goniocal::flash {
namespace {

std::vector<std::string> split(const std::string& text, char separator) {
  std::vector<std::string> parts;
  std::string part;
  std::istringstream in(text);
  while (std::getline(in, part, separator)) parts.push_back(part);
  if (text.empty() || text.back() == separator) parts.push_back("");  // an empty step is an error, not a no-op
  return parts;
}

std::vector<LineLevels> parse_steps(const std::string& text, const std::string& whole) {
  std::vector<LineLevels> steps;
  if (text.empty()) return steps;
  for (const std::string& step_text : split(text, ',')) {
    LineLevels step;
    for (std::string line : split(step_text, '&')) {
      int level = 1;
      if (!line.empty() && line[0] == '-') {
        level = 0;
        line.erase(0, 1);
      }
      int* target = line == "dtr" ? &step.dtr : line == "rts" ? &step.rts : nullptr;
      if (!target) {
        throw Error(ErrorKind::usage, "entry sequence '" + whole + "': '" + line +
                                          "' is not a line (only dtr and rts; GPIO lines are not supported)");
      }
      if (*target != -1) throw Error(ErrorKind::usage, "entry sequence '" + whole + "': " + line + " set twice in one step");
      *target = level;
    }
    steps.push_back(step);
  }
  return steps;
}

}  // namespace

EntrySequence parse_entry_sequence(const std::string& text) {
  const auto colon = text.find(':');
  if (colon != std::string::npos && text.find(':', colon + 1) != std::string::npos) {
    throw Error(ErrorKind::usage, "entry sequence '" + text + "': more than one ':'");
  }
  EntrySequence sequence;
  sequence.enter = parse_steps(text.substr(0, colon), text);
  if (colon != std::string::npos) sequence.exit = parse_steps(text.substr(colon + 1), text);
  return sequence;
}

void play_sequence(transport::Transport& line, const std::vector<LineLevels>& steps, std::chrono::milliseconds hold) {
  auto level = [](int l) { return l < 0 ? std::optional<bool>() : std::optional<bool>(l == 1); };
  for (const LineLevels& step : steps) {
    line.set_control_lines(level(step.dtr), level(step.rts));
    std::this_thread::sleep_for(hold);
  }
}

}  // namespace goniocal::flash
