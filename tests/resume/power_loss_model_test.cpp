// The power-loss replay's model (tests/support/power_loss.h) on small programs whose outcome is
// known, and the io layer's syncs through it: what a sync made durable survives every cut, what
// it did not can be lost or torn, an atomic replacement is the old or the new file.
#include <gtest/gtest.h>

#include <cstdlib>
#include <fstream>
#include <sstream>

#include "acquisition/journal.h"
#include "child_process.h"
#include "power_loss.h"

namespace goniocal {
namespace {

namespace fs = std::filesystem;
namespace pl = testing::power_loss;
using testing::TempDir;

// Runs the probe in `mode` under the trace shim; its trace.
std::vector<pl::Op> traced(const TempDir& dir, const std::string& mode) {
  const fs::path root = dir / "root";
  fs::create_directory(root);
  testing::CommandResult r;
  {
    pl::TracedChildren tracing(GONIOCAL_POWER_LOSS_SHIM, root, dir / "trace.log");
    r = testing::run_command({GONIOCAL_POWER_LOSS_PROBE, mode, root.string()});
  }
  EXPECT_EQ(r.exit_code, 0) << r.err;
  return pl::read_trace(dir / "trace.log");
}

std::optional<std::string> contents(const fs::path& p) {
  if (!fs::is_regular_file(p)) return std::nullopt;
  std::ifstream in(p, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

// Every state a cut after each operation leaves: the worst one and `random` random ones.
template <typename Check>
void every_state(const TempDir& dir, const std::vector<pl::Op>& ops, int random, Check check) {
  pl::Replay replay(ops);
  std::mt19937 rng(7);
  for (size_t end = 1; end <= ops.size(); ++end) {
    replay.advance_to(end);
    for (int k = 0; k <= random; ++k) {
      const fs::path state = dir / "state";
      fs::remove_all(state);
      replay.build(state, k == 0 ? pl::Cut::worst : pl::Cut::random, rng);
      check(replay, state, end, k == 0);
    }
  }
}

TEST(PowerLossModel, ADirectoryMadeDurablyKeepsItsFilesAndAPlainMkdirDoesNot) {
  TempDir durable_dir;
  const auto durable = traced(durable_dir, "durable-dirs");
  pl::Replay replay(durable);
  replay.advance_to(durable.size());
  std::mt19937 rng(1);
  replay.build(durable_dir / "state", pl::Cut::worst, rng);
  EXPECT_EQ(contents(durable_dir / "state" / "a" / "b" / "f"), "new");

  // std::filesystem::create_directories syncs no parent: a power cut may take the directory,
  // and the file synced inside it, away (what goniocal run's directory suffered before).
  TempDir plain_dir;
  const auto plain = traced(plain_dir, "plain-dirs");
  pl::Replay plain_replay(plain);
  plain_replay.advance_to(plain.size());
  plain_replay.build(plain_dir / "state", pl::Cut::worst, rng);
  EXPECT_FALSE(fs::exists(plain_dir / "state" / "a"));
  std::string synced;
  EXPECT_TRUE(plain_replay.durable_data("a/b/f", synced)) << "the file's data itself was synced";
  EXPECT_FALSE(plain_replay.durably_named("a/b/f", synced));
}

TEST(PowerLossModel, ADescriptorClosedInsideLibcAndReusedForASocketIsNotTakenForTheFile) {
  TempDir dir;
  const auto ops = traced(dir, "reused-descriptor");
  for (const pl::Op& op : ops) {
    if (op.kind != pl::Op::write) continue;
    EXPECT_NE(op.data, "not a file") << "the socket's bytes were recorded as a write to inode " << op.ino
                                     << " at offset " << static_cast<int64_t>(op.offset);
  }
  pl::Replay replay(ops);
  replay.advance_to(ops.size());  // a write at a negative offset threw std::length_error here
  std::mt19937 rng(1);
  replay.build(dir / "state", pl::Cut::worst, rng);
  EXPECT_EQ(contents(dir / "state" / "f"), "kept");
}

TEST(PowerLossModel, UnsyncedDataIsLostOrTornAtAByteNeverInvented) {
  TempDir dir;
  const auto ops = traced(dir, "unsynced");
  size_t torn = 0, whole = 0;
  every_state(dir, ops, 30, [&](const pl::Replay&, const fs::path& state, size_t end, bool worst) {
    const auto f = contents(state / "f");
    if (end < ops.size() || !f) return;  // before the directory sync the name may be missing
    if (worst) {
      EXPECT_EQ(*f, "") << "nothing of an unsynced write survives the worst cut";
    }
    const std::string hello = "hello";
    const bool prefix = hello.compare(0, f->size(), *f) == 0;
    const bool zeros = f->find_first_not_of('\0') == std::string::npos;
    EXPECT_TRUE(f->size() <= 5 && (prefix || zeros)) << "'" << *f << "'";
    torn += !f->empty() && f->size() < 5;
    whole += f->size() == 5;
  });
  EXPECT_GT(torn, 0u) << "random cuts tear the write";
}

TEST(PowerLossModel, AnAtomicReplacementIsTheOldOrTheNewFileAndTheNewOnceSynced) {
  TempDir dir;
  const auto ops = traced(dir, "replace");
  std::set<std::string> seen;
  every_state(dir, ops, 10, [&](const pl::Replay& replay, const fs::path& state, size_t end, bool worst) {
    const auto r = contents(state / "r");
    if (r) {
      EXPECT_TRUE(*r == "old" || *r == "new") << "'" << *r << "' after operation " << end;
      seen.insert(*r);
    }
    std::string synced;
    if (replay.durably_named("r", synced)) {
      EXPECT_TRUE(r.has_value()) << "a synced rename is kept";
      if (worst) {
        EXPECT_EQ(r, synced) << "the worst cut keeps nothing newer";
      }
    }
    if (worst && end == ops.size()) {
      EXPECT_EQ(r, "new");
    }
  });
  EXPECT_EQ(seen, (std::set<std::string>{"old", "new"}));
}

TEST(PowerLossModel, EveryJournalLineSyncedSurvivesAndATornOneIsNeverData) {
  TempDir dir;
  const auto ops = traced(dir, "journal");
  size_t torn = 0;
  every_state(dir, ops, 20, [&](const pl::Replay& replay, const fs::path& state, size_t end, bool) {
    std::string synced;
    const size_t acked = replay.durable_data("journal", synced)
                             ? static_cast<size_t>(std::count(synced.begin(), synced.end(), '\n'))
                             : 0;
    if (!fs::exists(state / "journal")) {
      EXPECT_EQ(acked, 0u) << "after operation " << end;
      return;
    }
    const auto j = acquisition::read_journal(state / "journal");
    EXPECT_GE(j.notes.size(), acked) << "after operation " << end;
    for (size_t i = 0; i < j.notes.size(); ++i) EXPECT_EQ(j.notes[i].message, "line " + std::to_string(i));
    torn += j.torn_bytes > 0;
  });
  EXPECT_GT(torn, 0u);
}

// goniocal-stm32rom keeps the chip's flash in a file (1 MiB + 16 option bytes) across runs.
TEST(PowerLossModel, TheRomModelsFlashImageIsTheOldOrTheNewWholeAndTheNewOnceSaved) {
  TempDir dir;
  const auto ops = traced(dir, "rom-image");
  pl::Replay replay(ops);
  std::mt19937 rng(3);
  const size_t image_size = 1024 * 1024 + 16;
  std::set<int> seen;
  for (size_t end = 1; end <= ops.size(); ++end) {
    replay.advance_to(end);
    for (int k = 0; k < 3; ++k) {
      const fs::path state = dir / "state";
      fs::remove_all(state);
      replay.build(state, k == 0 ? pl::Cut::worst : pl::Cut::random, rng);
      const auto image = contents(state / "flash.bin");
      if (!image) continue;
      ASSERT_EQ(image->size(), image_size) << "a torn image after operation " << end;
      seen.insert((*image)[0]);
    }
  }
  // The second save returned: its image must survive the worst cut (this needs the directory
  // fsync after the rename).
  const fs::path state = dir / "final";
  replay.build(state, pl::Cut::worst, rng);
  const auto image = contents(state / "flash.bin");
  ASSERT_TRUE(image.has_value()) << "the saved image is gone after a power cut";
  EXPECT_EQ((*image)[0], 2);
  EXPECT_EQ(seen, (std::set<int>{1, 2}));
}

}  // namespace
}  // namespace goniocal
