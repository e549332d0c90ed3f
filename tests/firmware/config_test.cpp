// Configuration: defaults, per-field ranges, cross-field rules, refusal leaves it unchanged.
#include <gtest/gtest.h>

#include <cstring>
#include <string>

#include "sim_rig.h"

namespace goniocal::firmware_test {
namespace {

constexpr uint32_t kStepHz = 100000;

TEST(Config, DefaultsAreConsistentAndSuitAOneArcsecTable) {
  rig_config c;
  rig_config_defaults(&c);
  const char* why = nullptr;
  EXPECT_EQ(rig_config_validate(&c, kStepHz, &why), RIG_CONFIG_OK) << (why ? why : "");
  EXPECT_EQ(c.axis[0].counts_per_rev, 1 << 23);
  EXPECT_EQ(c.axis[1].steps_per_rev, 200 * 64 * 180);
  // One arcsecond is 6.47 counts: the settle window must be well below it.
  EXPECT_LT(2 * c.axis[0].settle_window, 8388608 / 1296000 + 1);
}

TEST(Config, EveryFieldHasItsRangeChecked) {
  for (const rig_config_field_info* f = gp_config_fields; f->id != 0; ++f) {
    rig_config c;
    rig_config_defaults(&c);
    const char* why = nullptr;
    if (f->min > INT32_MIN) {
      EXPECT_EQ(rig_config_set(&c, f->id, 0, f->min - 1, kStepHz, &why), RIG_CONFIG_OUT_OF_RANGE)
          << f->name;
      EXPECT_STREQ(why, f->name);
    }
    if (f->max < INT32_MAX) {
      EXPECT_EQ(rig_config_set(&c, f->id, 0, f->max + 1, kStepHz, &why), RIG_CONFIG_OUT_OF_RANGE)
          << f->name;
    }
    int32_t value = 0;
    ASSERT_EQ(rig_config_get(&c, f->id, 0, &value), RIG_CONFIG_OK);
    EXPECT_EQ(value, f->default_value) << f->name;  // a refused set changed nothing
  }
}

struct Rule {
  uint16_t field;
  uint8_t axis;
  int32_t value;
  const char* mentions;
};

TEST(Config, CrossFieldRulesNameTheBrokenRule) {
  const Rule rules[] = {
      {RIG_CONFIG_MAX_SPEED, 0, 60000, "step tick"},
      {RIG_CONFIG_HOME_SPEED, 1, 48001, "HOME_SPEED"},
      {RIG_CONFIG_HOME_DIRECTION, 0, 0, "HOME_DIRECTION"},
      {RIG_CONFIG_SOFT_LIMIT_MIN, 0, 2097152, "SOFT_LIMIT_MIN"},
      {RIG_CONFIG_SOFT_LIMIT_MAX, 1, -2097152, "SOFT_LIMIT_MIN"},
      {RIG_CONFIG_SETTLE_WINDOW, 0, 1, "microstep"},
      {RIG_CONFIG_SETTLE_WINDOW, 0, 5000, "FOLLOWING_ERROR"},
      {RIG_CONFIG_SETTLE_TIMEOUT, 0, 50, "SETTLE_TIMEOUT"},
      {RIG_CONFIG_HEARTBEAT_TIMEOUT, 0, 10, "HEARTBEAT_TIMEOUT"},
      {RIG_CONFIG_COUNTS_PER_REV, 0, 4096, "COUNTS_PER_REV"},
  };
  for (const Rule& rule : rules) {
    rig_config c, before;
    rig_config_defaults(&c);
    before = c;
    const char* why = nullptr;
    EXPECT_EQ(rig_config_set(&c, rule.field, rule.axis, rule.value, kStepHz, &why),
              RIG_CONFIG_INCONSISTENT)
        << rule.field;
    ASSERT_NE(why, nullptr);
    EXPECT_NE(std::string(why).find(rule.mentions), std::string::npos) << why << " / " << rule.mentions;
    EXPECT_EQ(std::memcmp(&c, &before, sizeof c), 0) << "refused set changed the config";
  }
}

TEST(Config, UnknownFieldsAndAxes) {
  rig_config c;
  rig_config_defaults(&c);
  int32_t v;
  EXPECT_EQ(rig_config_get(&c, 999, 0, &v), RIG_CONFIG_UNKNOWN_FIELD);
  EXPECT_EQ(rig_config_get(&c, RIG_CONFIG_MAX_SPEED, 2, &v), RIG_CONFIG_BAD_AXIS);
  EXPECT_EQ(rig_config_get(&c, RIG_CONFIG_SETTLE_DWELL, 1, &v), RIG_CONFIG_BAD_AXIS);
  EXPECT_EQ(rig_config_set(&c, RIG_CONFIG_MAX_SPEED, 1, 40000, kStepHz, nullptr), RIG_CONFIG_OK);
  EXPECT_EQ(c.axis[1].max_speed, 40000);
  EXPECT_EQ(c.axis[0].max_speed, 48000);
}

TEST(Config, RefusedWhileMoving) {
  SimRig rig;
  ASSERT_EQ(rig_core_home(&rig.core, 0x1), RIG_OK);
  rig.run_ms(10);
  const char* why = nullptr;
  EXPECT_EQ(rig_core_config_set(&rig.core, RIG_CONFIG_ACCEL, 0, 1000, &why), RIG_CONFIG_BUSY);
  EXPECT_NE(why, nullptr);
}

}  // namespace
}  // namespace goniocal::firmware_test
