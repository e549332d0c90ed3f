// The ROM bootloader model against AN3155's byte sequences and the F405's flash semantics.
#include <gtest/gtest.h>

#include <memory>
#include <vector>

extern "C" {
#include "stm32rom.h"
}

namespace {

using Bytes = std::vector<uint8_t>;

class RomModel : public ::testing::Test {
 protected:
  void SetUp() override {
    rom_ = std::make_unique<stm32rom>();
    stm32rom_init(rom_.get(), &RomModel::capture, this);
    EXPECT_EQ(send({STM32ROM_SYNC}), Bytes{STM32ROM_ACK});
  }

  static void capture(void* user, const uint8_t* bytes, size_t length) {
    auto* self = static_cast<RomModel*>(user);
    self->reply_.insert(self->reply_.end(), bytes, bytes + length);
  }

  Bytes send(const Bytes& bytes) {
    reply_.clear();
    exit_ = stm32rom_receive(rom_.get(), bytes.data(), bytes.size());
    return reply_;
  }

  Bytes command(uint8_t code) { return send({code, static_cast<uint8_t>(code ^ 0xFF)}); }

  static Bytes address(uint32_t a) {
    Bytes b = {static_cast<uint8_t>(a >> 24), static_cast<uint8_t>(a >> 16), static_cast<uint8_t>(a >> 8),
               static_cast<uint8_t>(a)};
    b.push_back(static_cast<uint8_t>(b[0] ^ b[1] ^ b[2] ^ b[3]));
    return b;
  }

  bool write(uint32_t at, const Bytes& data) {
    if (command(STM32ROM_CMD_WRITE_MEMORY) != Bytes{STM32ROM_ACK}) return false;
    if (send(address(at)) != Bytes{STM32ROM_ACK}) return false;
    Bytes frame = {static_cast<uint8_t>(data.size() - 1)};
    frame.insert(frame.end(), data.begin(), data.end());
    uint8_t x = 0;
    for (uint8_t b : frame) x ^= b;
    frame.push_back(x);
    return send(frame) == Bytes{STM32ROM_ACK};
  }

  Bytes read(uint32_t at, size_t n) {
    if (command(STM32ROM_CMD_READ_MEMORY) != Bytes{STM32ROM_ACK}) return {};
    if (send(address(at)) != Bytes{STM32ROM_ACK}) return {};
    Bytes r = send({static_cast<uint8_t>(n - 1), static_cast<uint8_t>((n - 1) ^ 0xFF)});
    if (r.empty() || r[0] != STM32ROM_ACK) return {};
    return Bytes(r.begin() + 1, r.end());
  }

  bool erase_sectors(const std::vector<uint16_t>& sectors) {
    if (command(STM32ROM_CMD_EXTENDED_ERASE) != Bytes{STM32ROM_ACK}) return false;
    uint16_t n = static_cast<uint16_t>(sectors.size() - 1);
    Bytes frame = {static_cast<uint8_t>(n >> 8), static_cast<uint8_t>(n)};
    for (uint16_t s : sectors) {
      frame.push_back(static_cast<uint8_t>(s >> 8));
      frame.push_back(static_cast<uint8_t>(s));
    }
    uint8_t x = 0;
    for (uint8_t b : frame) x ^= b;
    frame.push_back(x);
    return send(frame) == Bytes{STM32ROM_ACK};
  }

  std::unique_ptr<stm32rom> rom_;
  Bytes reply_;
  stm32rom_exit exit_ = STM32ROM_RUNNING;
};

TEST_F(RomModel, IdentifiesAsAnF405WithBootloader31) {
  Bytes get = command(STM32ROM_CMD_GET);
  ASSERT_EQ(get.size(), 15u);
  EXPECT_EQ(get[0], STM32ROM_ACK);
  EXPECT_EQ(get[1], 11);  // bytes that follow minus one: version + 11 commands
  EXPECT_EQ(get[2], 0x31);
  EXPECT_EQ(get[13], STM32ROM_CMD_READOUT_UNPROTECT);
  EXPECT_EQ(get[14], STM32ROM_ACK);
  EXPECT_EQ(command(STM32ROM_CMD_GET_ID), (Bytes{STM32ROM_ACK, 0x01, 0x04, 0x13, STM32ROM_ACK}));
  EXPECT_EQ(command(STM32ROM_CMD_GET_VERSION), (Bytes{STM32ROM_ACK, 0x31, 0x00, 0x00, STM32ROM_ACK}));
}

TEST_F(RomModel, SectorLayoutIsTheF405s) {
  EXPECT_EQ(stm32rom_sector_of(0x08000000u), 0);
  EXPECT_EQ(stm32rom_sector_of(0x08003FFFu), 0);
  EXPECT_EQ(stm32rom_sector_of(0x08004000u), 1);
  EXPECT_EQ(stm32rom_sector_of(0x08010000u), 4);
  EXPECT_EQ(stm32rom_sector_of(0x08020000u), 5);
  EXPECT_EQ(stm32rom_sector_of(0x080E0000u), 11);
  EXPECT_EQ(stm32rom_sector_of(0x08100000u), -1);
  EXPECT_EQ(stm32rom_sector_size(4), 64u * 1024u);
}

TEST_F(RomModel, WritesReadBackAndFlashOnlyClearsBitsUntilErased) {
  ASSERT_TRUE(write(0x08000000u, {1, 2, 3, 4}));
  EXPECT_EQ(read(0x08000000u, 6), (Bytes{1, 2, 3, 4, 0xFF, 0xFF}));
  EXPECT_FALSE(write(0x08000000u, {0xFF, 2, 3, 4})) << "setting a bit without an erase must fail";
  EXPECT_EQ(read(0x08000000u, 4), (Bytes{1, 2, 3, 4})) << "a refused write changes nothing";
  ASSERT_TRUE(erase_sectors({0}));
  EXPECT_EQ(read(0x08000000u, 4), (Bytes{0xFF, 0xFF, 0xFF, 0xFF}));
}

TEST_F(RomModel, EraseTouchesOnlyTheSectorsNamedAndRefusesBadOnesWhole) {
  ASSERT_TRUE(write(0x08000000u, {0, 0, 0, 0}));
  ASSERT_TRUE(write(0x08004000u, {0, 0, 0, 0}));
  EXPECT_FALSE(erase_sectors({1, 12})) << "sector 12 does not exist on the F405";
  EXPECT_EQ(read(0x08004000u, 1), Bytes{0}) << "nothing erased when one sector is bad";
  ASSERT_TRUE(erase_sectors({1}));
  EXPECT_EQ(read(0x08004000u, 1), Bytes{0xFF});
  EXPECT_EQ(read(0x08000000u, 1), Bytes{0});
}

TEST_F(RomModel, CorruptedChecksumsAndComplementsAreNacked) {
  EXPECT_EQ(send({STM32ROM_CMD_GET, 0x00}), Bytes{STM32ROM_NACK});
  EXPECT_EQ(command(STM32ROM_CMD_READ_MEMORY), Bytes{STM32ROM_ACK});
  Bytes a = address(0x08000000u);
  a[4] ^= 1;
  EXPECT_EQ(send(a), Bytes{STM32ROM_NACK});
  EXPECT_EQ(command(STM32ROM_CMD_GET_ID)[0], STM32ROM_ACK) << "back in command state after a NACK";
  EXPECT_EQ(command(STM32ROM_CMD_READ_MEMORY), Bytes{STM32ROM_ACK});
  EXPECT_EQ(send(address(0x30000000u)), Bytes{STM32ROM_NACK}) << "no memory there";
}

TEST_F(RomModel, ReadProtectionRefusesReadsAndUnprotectMassErases) {
  ASSERT_TRUE(write(0x08000000u, {0x11, 0x22, 0x33, 0x44}));
  EXPECT_EQ(command(STM32ROM_CMD_READOUT_PROTECT), (Bytes{STM32ROM_ACK, STM32ROM_ACK}));
  EXPECT_EQ(exit_, STM32ROM_EXIT_RESET);
  stm32rom_reset(rom_.get());
  ASSERT_EQ(send({STM32ROM_SYNC}), Bytes{STM32ROM_ACK});
  EXPECT_TRUE(stm32rom_read_protected(rom_.get()));
  EXPECT_EQ(command(STM32ROM_CMD_READ_MEMORY), Bytes{STM32ROM_NACK});
  EXPECT_EQ(command(STM32ROM_CMD_WRITE_MEMORY), Bytes{STM32ROM_NACK});
  EXPECT_EQ(command(STM32ROM_CMD_GET_ID)[0], STM32ROM_ACK);
  EXPECT_EQ(command(STM32ROM_CMD_READOUT_UNPROTECT), (Bytes{STM32ROM_ACK, STM32ROM_ACK}));
  stm32rom_reset(rom_.get());
  ASSERT_EQ(send({STM32ROM_SYNC}), Bytes{STM32ROM_ACK});
  EXPECT_EQ(read(0x08000000u, 4), (Bytes{0xFF, 0xFF, 0xFF, 0xFF})) << "unprotecting wipes the secret";
}

TEST_F(RomModel, GoIntoFlashBootsAndGoIntoRamResets) {
  EXPECT_EQ(command(STM32ROM_CMD_GO), Bytes{STM32ROM_ACK});
  EXPECT_EQ(send(address(0x08000000u)), Bytes{STM32ROM_ACK});
  EXPECT_EQ(exit_, STM32ROM_EXIT_GO_FLASH);
  EXPECT_EQ(stm32rom_exit_address(rom_.get()), 0x08000000u);
  stm32rom_reset(rom_.get());
  ASSERT_EQ(send({STM32ROM_SYNC}), Bytes{STM32ROM_ACK});
  ASSERT_TRUE(write(0x20002000u, {0, 0, 0, 0}));  // a reset stub, as stm32flash -R writes
  EXPECT_EQ(command(STM32ROM_CMD_GO), Bytes{STM32ROM_ACK});
  EXPECT_EQ(send(address(0x20002000u)), Bytes{STM32ROM_ACK});
  EXPECT_EQ(exit_, STM32ROM_EXIT_RESET);
}

TEST_F(RomModel, WriteProtectedSectorsRefuseWritesAndErase) {
  Bytes frame = {0, 2};  // one sector: number 2
  frame.push_back(static_cast<uint8_t>(frame[0] ^ frame[1]));
  EXPECT_EQ(command(STM32ROM_CMD_WRITE_PROTECT), Bytes{STM32ROM_ACK});
  EXPECT_EQ(send(frame), Bytes{STM32ROM_ACK});
  EXPECT_EQ(exit_, STM32ROM_EXIT_RESET);
  stm32rom_reset(rom_.get());
  ASSERT_EQ(send({STM32ROM_SYNC}), Bytes{STM32ROM_ACK});
  EXPECT_FALSE(write(0x08008000u, {0, 0, 0, 0}));
  EXPECT_FALSE(erase_sectors({2}));
  EXPECT_TRUE(write(0x08000000u, {0, 0, 0, 0}));
}

}  // namespace
