#include "acquisition/journal.h"

#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <fstream>
#include <memory>
#include <random>
#include <thread>

#include "child_process.h"
#include "io/error.h"

namespace goniocal::acquisition {
namespace {

using goniocal::testing::TempDir;

Observation sample(int index) {
  Observation o;
  o.index = index;
  o.point = "led-3.75m";
  o.psi_deg = -12.0 + index * 1e-3;
  o.phi_deg = 0.1 * index;
  o.latched_psi_counts = -279620 + index;
  o.latched_phi_counts = index * 7;
  o.u = 1024.123456789012 + index;
  o.v = 987.000000000001;
  o.trigger_count = static_cast<uint32_t>(index + 1);
  o.frame_id = 65530u + static_cast<uint64_t>(index);
  return o;
}

void append_raw(const std::filesystem::path& p, const std::string& bytes) {
  std::ofstream(p, std::ios::binary | std::ios::app) << bytes;
}

std::string slurp(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

TEST(Journal, ASecondWriterIsRefusedWhileTheFirstWritesAndWelcomeAfter) {
  TempDir dir;
  auto first = std::make_unique<JournalWriter>(dir / "journal");
  first->append(sample(0));
  try {
    JournalWriter second(dir / "journal");
    FAIL() << "two writers of one journal";
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), ErrorKind::usage) << e.what();
    EXPECT_NE(std::string(e.what()).find("another goniocal run"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find((dir / "journal").string()), std::string::npos) << e.what();
  }
  first->append(sample(1));  // the refused writer changed nothing
  first.reset();
  JournalWriter after(dir / "journal");
  EXPECT_EQ(after.existing().observations.size(), 2u);
}

TEST(Journal, RecordsRoundTripExactly) {
  TempDir dir;
  {
    JournalWriter w(dir / "journal");
    for (int i = 0; i < 5; ++i) w.append(sample(i));
    w.append(JournalNote{"resume", "resumed after a crash", 42});
  }
  JournalContents c = read_journal(dir / "journal");
  ASSERT_EQ(c.observations.size(), 5u);
  EXPECT_EQ(c.observations[3].u, sample(3).u) << "doubles survive bit for bit";
  EXPECT_EQ(c.observations[4].frame_id, sample(4).frame_id);
  EXPECT_EQ(c.observations[2].latched_psi_counts, sample(2).latched_psi_counts);
  ASSERT_EQ(c.notes.size(), 1u);
  EXPECT_EQ(c.notes[0].message, "resumed after a crash");
  EXPECT_EQ(c.torn_bytes, 0u);
}

TEST(Journal, BoardViewsKeepTheirCornersAndWhyAViewHasNone) {
  TempDir dir;
  Observation view = sample(0);
  view.board_status = "ok";
  view.corners = {{0, 101.25, 202.5, 0.01}, {7, 301.125, 402.0625, 0.02}};
  Observation empty = sample(1);
  empty.board_status = "no board: the four bars were not found";
  {
    JournalWriter w(dir / "journal");
    w.append(view);
    w.append(empty);
  }
  const JournalContents c = read_journal(dir / "journal");
  ASSERT_EQ(c.observations.size(), 2u);
  ASSERT_EQ(c.observations[0].corners.size(), 2u);
  EXPECT_EQ(c.observations[0].corners[1].id, 7);
  EXPECT_EQ(c.observations[0].corners[1].v, 402.0625);
  EXPECT_EQ(c.observations[1].board_status, empty.board_status);
  EXPECT_TRUE(c.observations[1].corners.empty());
  EXPECT_TRUE(read_journal(dir / "journal").observations[0].board_status == "ok");

  Observation bad = sample(2);
  bad.board_status = "ok";
  bad.corners = {{3, std::nan(""), 1.0, 0.0}};
  JournalWriter w(dir / "journal");
  try {
    w.append(bad);
    ADD_FAILURE() << "a NaN corner was journaled";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("corner 3 is not finite"), std::string::npos) << e.what();
  }
}

TEST(Journal, ATornLastLineIsIgnoredAndCutBeforeTheNextAppend) {
  TempDir dir;
  { JournalWriter(dir / "journal").append(sample(0)); }
  const std::string clean = slurp(dir / "journal");
  append_raw(dir / "journal", clean.substr(0, clean.size() / 2));  // the crash hit mid-line
  JournalContents c = read_journal(dir / "journal");
  EXPECT_EQ(c.observations.size(), 1u);
  EXPECT_GT(c.torn_bytes, 0u);
  {
    JournalWriter w(dir / "journal");
    w.append(sample(1));
  }
  c = read_journal(dir / "journal");
  EXPECT_EQ(c.observations.size(), 2u);
  EXPECT_EQ(c.torn_bytes, 0u);
  EXPECT_EQ(c.observations[1].index, 1);
}

TEST(Journal, ZerosLeftByAPowerCutAreATornTail) {
  TempDir dir;
  { JournalWriter(dir / "journal").append(sample(0)); }
  append_raw(dir / "journal", std::string(512, '\0'));
  JournalContents c = read_journal(dir / "journal");
  EXPECT_EQ(c.observations.size(), 1u);
  EXPECT_EQ(c.torn_bytes, 512u);
}

TEST(Journal, CorruptionBeforeTheEndIsAnErrorNamingTheLine) {
  TempDir dir;
  {
    JournalWriter w(dir / "journal");
    for (int i = 0; i < 3; ++i) w.append(sample(i));
  }
  std::string text = slurp(dir / "journal");
  const size_t second_line = text.find('\n') + 1;
  text[second_line + 20] ^= 0x01;  // one flipped bit in line 2
  std::ofstream(dir / "journal", std::ios::binary) << text;
  try {
    read_journal(dir / "journal");
    FAIL() << "corruption went unnoticed";
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), ErrorKind::bad_input);
    EXPECT_NE(std::string(e.what()).find("line 2: checksum mismatch"), std::string::npos) << e.what();
  }
  EXPECT_THROW(JournalWriter(dir / "journal"), Error) << "no appending to a corrupted journal";
}

TEST(Journal, APositionRecordedTwiceIsAnError) {
  TempDir dir;
  {
    JournalWriter w(dir / "journal");
    w.append(sample(7));
    w.append(sample(7));
    w.append(sample(8));
  }
  try {
    read_journal(dir / "journal");
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("position 7 recorded twice"), std::string::npos) << e.what();
  }
}

TEST(Journal, NonFiniteValuesAreRefusedNotWrittenAsNull) {
  TempDir dir;
  JournalWriter w(dir / "journal");
  Observation bad = sample(0);
  bad.u = std::nan("");
  EXPECT_THROW(w.append(bad), Error);
  EXPECT_TRUE(read_journal(dir / "journal").observations.empty());
}

// A writer killed with SIGKILL at random moments: every reading afterwards is a clean prefix.
TEST(Journal, SurvivesKillNineAtRandomMoments) {
  TempDir dir;
  std::mt19937 rng(12345);
  int expected_next = 0;
  for (int round = 0; round < 6; ++round) {
    pid_t pid = ::fork();
    ASSERT_GE(pid, 0);
    if (pid == 0) {
      JournalWriter w(dir / "journal");
      int next = static_cast<int>(w.existing().observations.size());
      for (;;) w.append(sample(next++));
    }
    std::this_thread::sleep_for(std::chrono::microseconds(std::uniform_int_distribution<int>(2000, 40000)(rng)));
    ::kill(pid, SIGKILL);
    int status = 0;
    ::waitpid(pid, &status, 0);
    JournalContents c = read_journal(dir / "journal");
    ASSERT_GE(static_cast<int>(c.observations.size()), expected_next);
    for (size_t i = 0; i < c.observations.size(); ++i) ASSERT_EQ(c.observations[i].index, static_cast<int>(i));
    expected_next = static_cast<int>(c.observations.size());
  }
  EXPECT_GT(expected_next, 0);
}

}  // namespace
}  // namespace goniocal::acquisition
