// goniocal-power-loss: a real `goniocal run` against the emulated rig under the power-loss trace
// shim, then, for many crash points (every fsync/fdatasync boundary and random moments between
// them), the directory a power cut would have left (tests/support/power_loss.h has the model).
// Every state is checked as it lies on disk; some are also resumed with `goniocal run --resume`
// on the same rig and the finished run checked. docs/RELIABILITY.md "Power loss".
//
//   goniocal-power-loss --cli goniocal --rig goniocal-rig-emulator --shim libgoniocal_power_loss_trace.so
//       [--work DIR] [--psi FROM TO STEP] [--phi FROM TO STEP] [--between N] [--random-cuts N]
//       [--resumes N] [--nested N] [--nested-resumes N] [--kinds torn,mid-run,solving|none] [--seed N] [--json FILE]
//
// On each state: every position whose journal line was fdatasync'd is there, once, byte for byte;
// the journal reads back as nothing but lines the run wrote whole (a torn line is never data);
// every file replaced atomically (RESULT.json, plan.json, run_stats.json, ...) is one of the
// versions the run renamed onto it, and present once the run had synced its directory after the
// rename. A resumed state must finish (exit 0) with every planned position once, the kept lines
// unchanged, a readable RESULT.json and every spot on the ground truth.
// Exit status 0 when every check held, 1 otherwise, 2 on a usage error.
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <optional>
#include <random>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "acquisition/journal.h"
#include "calib/result.h"
#include "child_process.h"
#include "power_loss.h"
#include "run_check.h"

namespace fs = std::filesystem;
using goniocal::testing::ChildProcess;
using goniocal::testing::run_command;
namespace pl = goniocal::testing::power_loss;

namespace {

struct Options {
  std::string cli, rig, shim, work, json;
  std::vector<std::string> psi = {"-2", "2", "2"}, phi = {"-2", "2", "2"};
  int between = 1;      // random crash points between two sync points
  int random_cuts = 1;  // random states per crash point, besides the worst one
  int resumes = 0;      // states resumed with goniocal run --resume, spread over the run (besides
                        // the first of each kind: torn journal, mid-run, solving)
  int nested = 0;       // resumes traced in turn, and the states a cut during them leaves checked
  int nested_resumes = 0;  // states of each such resume resumed again
  unsigned seed = 1;
  std::set<std::string> kinds = {"torn", "mid-run", "solving"};  // first states of these kinds resumed
};

std::string read_file(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

void write_file(const fs::path& p, const std::string& text) {
  std::ofstream out(p, std::ios::binary);
  out << text;
}

// The positions in journal text (its whole lines only), through the product's own reader.
std::set<int> positions_in(const std::string& text, const fs::path& scratch) {
  write_file(scratch, text.substr(0, text.rfind('\n') + 1));
  std::set<int> indices;
  for (const auto& o : goniocal::acquisition::read_journal(scratch).observations) indices.insert(o.index);
  return indices;
}

bool is_temporary(const std::string& name) { return name.size() > 1 && name[0] == '.' && name.find(".tmp") != std::string::npos; }

struct Totals {
  size_t crash_points = 0, states = 0, resumed = 0, resumes_refused = 0;
  size_t acknowledged = 0, lost = 0, torn_read_as_data = 0, atomic_mixed = 0, atomic_missing = 0;
  size_t temporaries_left = 0, torn_lines_cut = 0, writes_torn = 0, writes_zeroed = 0;
  size_t nested_traces = 0, nested_crash_points = 0, nested_states = 0;
  std::vector<std::string> failures;
};

struct Context {
  Options options;
  fs::path work;
  std::string pty, camera, truth;
  std::set<int> planned;
  std::mt19937 rng;
  Totals t;
  bool keep_failures = false;
  int failed = 0;
  int nested_left = 0;  // resumes still to be traced and cut in turn
};

void explore(Context& c, const std::vector<pl::Op>& ops, const std::string& final_journal, int depth,
             const std::string& prefix);

// Checks one built state; `resume` also runs goniocal run --resume on it (traced, and its own
// crash states explored, while --nested allows). `final_journal`: the traced session's journal
// when it finished.
void check_state(Context& c, const pl::Replay& replay, const fs::path& state, const std::string& final_journal,
                 int depth, const std::string& label, bool resume) {
  Totals& t = c.t;
  auto fail = [&](const std::string& why) { t.failures.push_back(label + ": " + why); };
  const fs::path run = state / "run";
  const fs::path scratch = c.work / "scratch-journal";
  std::string durable;
  const bool has_journal = replay.durable_data("run/journal", durable);
  const std::set<int> acked = has_journal ? positions_in(durable, scratch) : std::set<int>{};
  t.acknowledged += acked.size();
  const std::string before = fs::exists(run / "journal") ? read_file(run / "journal") : "";

  // The journal as it lies on disk.
  size_t kept_bytes = 0;
  std::set<int> on_disk;
  if (fs::exists(run / "journal")) {
    const std::string text = read_file(run / "journal");
    try {
      const auto contents = goniocal::acquisition::read_journal(run / "journal");
      kept_bytes = contents.valid_bytes;
      t.torn_lines_cut += contents.torn_bytes > 0;
      for (const auto& o : contents.observations) on_disk.insert(o.index);
      if (final_journal.compare(0, kept_bytes, text, 0, kept_bytes) != 0) {
        ++t.torn_read_as_data;
        fail("the journal reads as data bytes the run never wrote whole there");
      }
    } catch (const std::exception& e) {
      fail(std::string("the journal does not read: ") + e.what());
    }
  }
  size_t lost = 0;
  for (int i : acked) lost += !on_disk.count(i);
  if (lost > 0) fail(std::to_string(lost) + " acknowledged position(s) missing from the journal on disk");
  t.lost += lost;

  // Files replaced atomically: the old or the new version, never a mix; present once synced.
  for (const auto& [path, versions] : replay.renamed_versions()) {
    std::string synced;
    const bool must_exist = replay.durably_named(path, synced);
    const fs::path p = state / path;
    if (!fs::exists(p)) {
      if (must_exist) {
        ++t.atomic_missing;
        fail(path + " is gone although its rename was synced");
      }
      continue;
    }
    if (!versions.count(read_file(p))) {
      ++t.atomic_mixed;
      fail(path + " is none of the versions the run wrote");
    }
  }
  if (fs::is_directory(run)) {
    for (const auto& e : fs::recursive_directory_iterator(run)) t.temporaries_left += is_temporary(e.path().filename().string());
  }
  if (!resume) return;
  if (getenv("GONIOCAL_POWER_LOSS_VERBOSE")) std::cerr << "resuming " << label << "\n";

  // Carry on as a person would after the power came back.
  ++t.resumed;
  std::vector<std::string> argv = {c.options.cli, "run", "--resume", run.string(), "--port", c.pty, "--camera",
                                   c.camera, "--no-progress"};
  const bool trace = c.nested_left > 0 && depth == 0;
  const fs::path nested_log = c.work / ("trace-nested-" + std::to_string(t.nested_traces) + ".log");
  goniocal::testing::CommandResult r;
  {
    std::optional<pl::TracedChildren> tracing;
    if (trace) tracing.emplace(c.options.shim, state, nested_log);
    r = run_command(argv, std::chrono::seconds(300));
  }
  if (r.exit_code != 0) {
    if (acked.empty() && !fs::exists(run / "plan.json")) {
      ++t.resumes_refused;  // nothing was journaled yet: the run is simply started again
      return;
    }
    fail("goniocal run --resume exited " + std::to_string(r.exit_code) + ": " + r.err.substr(0, 400));
    return;
  }
  const goniocal::fault::RunCheck check = goniocal::fault::check_run(run, c.truth);
  if (!check.ok()) fail("after the resume: " + goniocal::fault::to_json(check));
  const std::string after = read_file(run / "journal");
  if (after.compare(0, kept_bytes, before, 0, kept_bytes) != 0) fail("the resume changed journal lines it kept");
  try {
    goniocal::calib::read_result_json(run / "RESULT.json");
  } catch (const std::exception& e) {
    fail(std::string("RESULT.json after the resume: ") + e.what());
  }
  // What the cut left half-written between mkstemp and rename is gone once the resume has run.
  for (const auto& e : fs::recursive_directory_iterator(run)) {
    if (is_temporary(e.path().filename().string())) fail("the resume left the cut's temporary " + e.path().string());
  }
  if (!trace) return;
  // The power fails again, this time during the resume (cutting off a torn line, measuring the
  // rest, solving): the same checks on every state it could leave.
  --c.nested_left;
  ++t.nested_traces;
  std::vector<pl::Op> nested;
  try {
    nested = pl::read_trace(nested_log);
  } catch (const std::exception& e) {
    fail(e.what());
    return;
  }
  explore(c, nested, after, depth + 1, label + ", then during its resume: ");
}

// Crash points of one traced session: right after every sync, random moments between two syncs,
// and the end; at each the worst state and --random-cuts random ones, all checked.
void explore(Context& c, const std::vector<pl::Op>& ops, const std::string& final_journal, int depth,
             const std::string& prefix) {
  const Options& o = c.options;
  Totals& t = c.t;
  const std::vector<size_t> syncs = pl::sync_points(ops);
  std::set<size_t> points(syncs.begin(), syncs.end());
  size_t previous = 1;
  for (size_t s : syncs) {
    for (int k = 0; k < o.between && s > previous + 1; ++k) {
      points.insert(std::uniform_int_distribution<size_t>(previous + 1, s - 1)(c.rng));
    }
    previous = s;
  }
  points.insert(ops.size());  // the session's very end
  (depth == 0 ? t.crash_points : t.nested_crash_points) += points.size();
  const size_t total_states = points.size() * static_cast<size_t>(1 + o.random_cuts);
  // Resumed states: spread evenly over the run, random cuts preferred (they tear writes).
  std::set<size_t> resume_at;
  const int resumes = depth == 0 ? o.resumes : o.nested_resumes;
  for (int k = 0; k < resumes && total_states > 0; ++k) {
    size_t at = (static_cast<size_t>(k) * 2 + 1) * total_states / (static_cast<size_t>(resumes) * 2);
    if (o.random_cuts > 0 && at % static_cast<size_t>(1 + o.random_cuts) == 0) ++at;
    resume_at.insert(std::min(at, total_states - 1));
  }

  pl::Replay replay(ops);
  size_t state_number = 0;
  std::set<std::string> resumed_kinds;
  for (size_t point : points) {
    replay.advance_to(point);
    for (int cut = 0; cut <= o.random_cuts; ++cut, ++state_number) {
      const fs::path state = c.work / ("state-" + std::to_string(depth));
      fs::remove_all(state);
      const pl::StateInfo info = replay.build(state, cut == 0 ? pl::Cut::worst : pl::Cut::random, c.rng);
      ++(depth == 0 ? t.states : t.nested_states);
      t.writes_torn += info.writes_torn;
      t.writes_zeroed += info.writes_zeroed;
      const std::string label = prefix + "state " + std::to_string(state_number) + " (" + (cut == 0 ? "worst" : "random") +
                                " cut after operation " + std::to_string(point) + " of " + std::to_string(ops.size()) + ")";
      // Besides the evenly spread ones, the first state of each kind that matters is resumed: a
      // journal ending in a torn line, a cut in the middle of measuring with nothing unsynced
      // kept, and every position journaled but no RESULT.json yet.
      std::string journal_text;
      const bool has_journal = fs::exists(state / "run" / "journal");
      if (has_journal) journal_text = read_file(state / "run" / "journal");
      const bool torn = has_journal && !journal_text.empty() && journal_text.back() != '\n';
      const size_t kept = has_journal ? static_cast<size_t>(std::count(journal_text.begin(), journal_text.end(), '\n')) : 0;
      std::string kind;
      if (torn) kind = "torn";
      else if (cut == 0 && kept > 1 && kept * 2 >= c.planned.size() && kept < c.planned.size()) kind = "mid-run";
      else if (kept >= c.planned.size() && !fs::exists(state / "run" / "RESULT.json")) kind = "solving";
      const bool first_of_kind = depth == 0 && o.kinds.count(kind) && resumed_kinds.insert(kind).second;
      const size_t failures = t.failures.size();
      check_state(c, replay, state, final_journal, depth, label + (first_of_kind ? " [" + kind + "]" : ""),
                  resume_at.count(state_number) > 0 || first_of_kind);
      if (t.failures.size() > failures && fs::exists(state)) {
        const fs::path keep = c.work / ("failed-" + std::to_string(c.failed++));
        fs::rename(state, keep);
        if (c.keep_failures) t.failures.back() += " (kept in " + keep.string() + ")";
      }
    }
  }
}

int usage(const std::string& why) {
  std::cerr << "goniocal-power-loss: error: " << why << "\n";
  return 2;
}

}  // namespace

int main(int argc, char** argv) {
  Context c;
  Options& o = c.options;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto value = [&]() -> std::string {
      if (i + 1 >= argc) throw std::runtime_error(a + " needs a value");
      return argv[++i];
    };
    try {
      if (a == "--cli") o.cli = value();
      else if (a == "--rig") o.rig = value();
      else if (a == "--shim") o.shim = value();
      else if (a == "--work") o.work = value();
      else if (a == "--json") o.json = value();
      else if (a == "--between") o.between = std::stoi(value());
      else if (a == "--random-cuts") o.random_cuts = std::stoi(value());
      else if (a == "--resumes") o.resumes = std::stoi(value());
      else if (a == "--nested") o.nested = std::stoi(value());
      else if (a == "--nested-resumes") o.nested_resumes = std::stoi(value());
      else if (a == "--kinds") {
        o.kinds.clear();
        std::istringstream list(value());
        for (std::string k; std::getline(list, k, ',');) {
          if (k != "torn" && k != "mid-run" && k != "solving" && k != "none") throw std::runtime_error("--kinds: unknown kind '" + k + "'");
          o.kinds.insert(k);
        }
      }
      else if (a == "--seed") o.seed = static_cast<unsigned>(std::stoul(value()));
      else if (a == "--psi" || a == "--phi") {
        auto& axis = a == "--psi" ? o.psi : o.phi;
        axis = {value(), value(), value()};
      } else return usage("unknown option '" + a + "'");
    } catch (const std::exception& e) {
      return usage(e.what());
    }
  }
  if (o.cli.empty() || o.rig.empty() || o.shim.empty()) return usage("--cli, --rig and --shim are needed");
  std::unique_ptr<goniocal::testing::TempDir> temp;
  if (o.work.empty()) {
    temp = std::make_unique<goniocal::testing::TempDir>();
    c.work = temp->path();
  } else {
    c.work = o.work;
    if (fs::exists(c.work) && !fs::is_empty(c.work)) return usage("--work " + o.work + " is not empty");
    fs::create_directories(c.work);
  }
  c.work = fs::canonical(c.work);
  c.truth = (c.work / "truth.json").string();
  ChildProcess rig({o.rig, "--truth-out", c.truth, "--control", (c.work / "control").string()});
  auto p = rig.wait_for_line("pty ", std::chrono::seconds(900));
  auto cam = rig.wait_for_line("camera ", std::chrono::seconds(30));
  if (!p || !cam || !rig.wait_for_line("ready", std::chrono::seconds(30))) {
    std::cerr << "goniocal-power-loss: the emulated rig did not start\n";
    return 1;
  }
  c.pty = *p;
  c.camera = *cam;

  // The run, traced.
  const fs::path traced = c.work / "traced", trace = c.work / "trace.log";
  fs::create_directory(traced);
  std::vector<std::string> run_argv = {o.cli, "run", "--dir", (traced / "run").string(), "--port", c.pty, "--camera", c.camera,
                                       "--no-progress", "--psi", o.psi[0], o.psi[1], o.psi[2], "--phi", o.phi[0], o.phi[1], o.phi[2]};
  goniocal::testing::CommandResult traced_run;
  {
    pl::TracedChildren tracing(o.shim, traced, trace);
    traced_run = run_command(run_argv, std::chrono::seconds(600));
  }
  if (traced_run.exit_code != 0) {
    std::cerr << "goniocal-power-loss: the traced run failed (exit " << traced_run.exit_code << "): " << traced_run.err;
    return 1;
  }
  const std::string final_journal = read_file(traced / "run" / "journal");
  c.planned = positions_in(final_journal, c.work / "scratch-journal");

  std::vector<pl::Op> ops;
  try {
    ops = pl::read_trace(trace);
  } catch (const std::exception& e) {
    std::cerr << "goniocal-power-loss: " << e.what() << "\n";
    return 1;
  }
  const std::vector<size_t> syncs = pl::sync_points(ops);
  c.rng.seed(o.seed);
  c.keep_failures = !temp;
  c.nested_left = o.nested;
  explore(c, ops, final_journal, 0, "");
  const Totals& t = c.t;

  std::ostringstream report;
  report << "| power loss (" << c.planned.size() << " positions, " << ops.size() << " file operations, "
         << syncs.size() << " syncs) | count |\n| --- | ---: |\n"
         << "| crash points tried | " << t.crash_points << " |\n"
         << "| states built (worst cut + " << o.random_cuts << " random per point) | " << t.states << " |\n"
         << "| resumes traced and cut in turn: crash points / states | " << t.nested_traces << ": "
         << t.nested_crash_points << " / " << t.nested_states << " |\n"
         << "| writes torn / zeroed in them | " << t.writes_torn << " / " << t.writes_zeroed << " |\n"
         << "| states whose journal ended in a torn line (cut off on reading) | " << t.torn_lines_cut << " |\n"
         << "| states resumed with goniocal run --resume (refused: nothing journaled yet) | " << t.resumed << " ("
         << t.resumes_refused << ") |\n"
         << "| acknowledged positions, summed over the states | " << t.acknowledged << " |\n"
         << "| acknowledged positions lost | **" << t.lost << "** |\n"
         << "| torn lines read as data | " << t.torn_read_as_data << " |\n"
         << "| atomic files mixed / missing after their synced rename | " << t.atomic_mixed << " / " << t.atomic_missing << " |\n"
         << "| temporaries the cut left beside atomic files (the resume removes them) | " << t.temporaries_left << " |\n"
         << "| failed checks | " << t.failures.size() << " |\n";
  std::cout << report.str();
  for (size_t i = 0; i < t.failures.size() && i < 20; ++i) std::cout << "FAIL " << t.failures[i] << "\n";
  if (!o.json.empty()) {
    std::ostringstream j;
    j << "{\"positions\": " << c.planned.size() << ", \"operations\": " << ops.size() << ", \"syncs\": " << syncs.size()
      << ", \"crash_points\": " << t.crash_points << ", \"states\": " << t.states << ", \"resumed\": " << t.resumed
      << ", \"nested_traces\": " << t.nested_traces << ", \"nested_crash_points\": " << t.nested_crash_points
      << ", \"nested_states\": " << t.nested_states << ", \"resumes_refused\": " << t.resumes_refused << ", \"acknowledged\": " << t.acknowledged << ", \"lost\": " << t.lost
      << ", \"torn_read_as_data\": " << t.torn_read_as_data << ", \"atomic_mixed\": " << t.atomic_mixed
      << ", \"atomic_missing\": " << t.atomic_missing << ", \"failures\": " << t.failures.size() << "}\n";
    write_file(o.json, j.str());
  }
  return t.failures.empty() ? 0 : 1;
}
