#include "flash/entry_sequence.h"

#include <gtest/gtest.h>

#include "io/error.h"

namespace goniocal::flash {
namespace {

TEST(EntrySequence, ReadsStm32flashStyleSequences) {
  EntrySequence s = parse_entry_sequence("-rts&dtr,rts:rts");
  ASSERT_EQ(s.enter.size(), 2u);
  EXPECT_EQ(s.enter[0].rts, 0);
  EXPECT_EQ(s.enter[0].dtr, 1);
  EXPECT_EQ(s.enter[1].rts, 1);
  EXPECT_EQ(s.enter[1].dtr, -1) << "a line not named in a step is left alone";
  ASSERT_EQ(s.exit.size(), 1u);
  EXPECT_EQ(s.exit[0].rts, 1);
  EXPECT_TRUE(parse_entry_sequence("dtr").exit.empty());
}

TEST(EntrySequence, RefusesWhatItCannotDrive) {
  for (const char* bad : {"rts&rts", "gpio4", "-dtr,,rts", "rts:dtr:rts", "cts"}) {
    try {
      parse_entry_sequence(bad);
      ADD_FAILURE() << bad << " was accepted";
    } catch (const Error& e) {
      EXPECT_EQ(e.kind(), ErrorKind::usage) << bad;
      EXPECT_NE(std::string(e.what()).find(bad), std::string::npos) << "names the sequence: " << e.what();
    }
  }
}

}  // namespace
}  // namespace goniocal::flash
