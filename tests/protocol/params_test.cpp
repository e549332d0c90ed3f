// The parameter table (goniocal/protocol/params.h, SPEC.md 6.4) and the message table's
// per-command facts (idempotency, reply names) that both sides read.
#include <gtest/gtest.h>

#include <set>
#include <string>

#include "goniocal/protocol/messages.h"
#include "goniocal/protocol/params.h"

namespace {

TEST(Params, EveryFieldHasAUniqueIdThatFitsTheNativeAddressAndADefaultInItsRange) {
  std::set<uint16_t> ids;
  std::set<std::string> names;
  ASSERT_GT(gp_config_field_count, 0u);
  EXPECT_EQ(gp_config_fields[gp_config_field_count].id, 0) << "the terminating row";
  for (size_t i = 0; i < gp_config_field_count; ++i) {
    const gp_config_field& f = gp_config_fields[i];
    SCOPED_TRACE(f.name);
    EXPECT_TRUE(ids.insert(f.id).second);
    EXPECT_TRUE(names.insert(f.name).second);
    EXPECT_GT(f.id, 0);
    EXPECT_LT(f.id, 0x800) << "field << 4 must stay below bit 15";
    EXPECT_LE(f.min, f.default_value);
    EXPECT_LE(f.default_value, f.max);
    EXPECT_EQ(gp_config_field_find(f.id), &f);
    for (uint8_t axis = 0; axis < (f.per_axis ? GP_AXIS_COUNT : 1u); ++axis) {
      gp_param_target t;
      ASSERT_TRUE(gp_param_resolve(GP_PARAM_NATIVE_ID(f.id, axis), &t));
      EXPECT_EQ(t.field, &f);
      EXPECT_EQ(t.axis, axis);
      EXPECT_EQ(t.named, nullptr);
    }
    gp_param_target t;
    EXPECT_FALSE(gp_param_resolve(GP_PARAM_NATIVE_ID(f.id, f.per_axis ? GP_AXIS_COUNT : 1u), &t))
        << "an axis the field does not have";
  }
  EXPECT_EQ(gp_config_field_find(0), nullptr);
  EXPECT_EQ(gp_config_field_find(12), nullptr);
}

TEST(Params, NamedParametersResolveToTheirFieldAndAxisAndNothingElseDoes) {
  std::set<uint16_t> claimed;
  for (size_t i = 0; i < gp_param_count; ++i) {
    const gp_param& p = gp_params[i];
    SCOPED_TRACE(p.name);
    const gp_config_field* field = gp_config_field_find(p.field);
    ASSERT_NE(field, nullptr);
    EXPECT_EQ(p.id & GP_PARAM_NATIVE, 0);
    EXPECT_TRUE(!p.per_axis || field->per_axis) << "a per-axis parameter needs a per-axis field";
    EXPECT_TRUE(!p.both_axes || (field->per_axis && !p.per_axis));
    for (uint8_t axis = 0; axis < (p.per_axis ? GP_AXIS_COUNT : 1u); ++axis) {
      EXPECT_TRUE(claimed.insert(static_cast<uint16_t>(p.id + axis)).second);
      gp_param_target t;
      ASSERT_TRUE(gp_param_resolve(static_cast<uint16_t>(p.id + axis), &t));
      EXPECT_EQ(t.named, &p);
      EXPECT_EQ(t.field, field);
      EXPECT_EQ(t.axis, p.both_axes ? 0 : axis);
    }
  }
  for (unsigned id = 0; id < GP_PARAM_NATIVE; ++id) {
    gp_param_target t;
    EXPECT_EQ(gp_param_resolve(static_cast<uint16_t>(id), &t) != 0, claimed.count(static_cast<uint16_t>(id)) == 1) << id;
  }
}

TEST(MessageTable, QueriesAreIdempotentCommandsThatActAreNotAndRepliesAreNamedFromTheTable) {
  const std::set<uint8_t> queries = {GP_MSG_IDENTIFY, GP_MSG_GET_STATUS, GP_MSG_CONFIG_GET, GP_MSG_HEARTBEAT};
  for (size_t i = 0; i < gp_message_table_size; ++i) {
    const gp_message_desc& m = gp_message_table[i];
    SCOPED_TRACE(m.name);
    if (m.kind == GP_KIND_COMMAND) {
      EXPECT_GE(m.type, GP_MSG_COMMAND_FIRST);
      EXPECT_LE(m.type, GP_MSG_COMMAND_LAST);
      EXPECT_EQ(m.idempotent != 0, queries.count(m.type) == 1);
      EXPECT_EQ(std::string(gp_message_name(static_cast<uint8_t>(m.type | GP_RESPONSE_BIT))), std::string(m.name) + " reply");
    } else {
      EXPECT_EQ(m.idempotent, 0);
      EXPECT_EQ(m.reply_name, nullptr);
    }
  }
  EXPECT_STREQ(gp_message_name(0xC0), "unknown message") << "HOMED | 0x80 is no reply";
  EXPECT_STREQ(gp_message_name(0xBF), "unknown message");
}

TEST(MessageTable, EachEventLayoutIsTheLayoutOfItsStruct) {
  EXPECT_EQ(gp_find_message(GP_MSG_EVENT_HOMED)->request, &gp_layout_of<gp_homed_event>());
  EXPECT_EQ(gp_find_message(GP_MSG_EVENT_SETTLED)->request, &gp_layout_of<gp_settled_event>());
  EXPECT_EQ(gp_find_message(GP_MSG_EVENT_TRIGGERED)->request, &gp_layout_of<gp_triggered_event>());
  EXPECT_EQ(gp_find_message(GP_MSG_EVENT_FAULT)->request, &gp_layout_of<gp_fault_event>());
  EXPECT_EQ(gp_layout_of<gp_status_reply>().struct_size, sizeof(gp_status_reply));
}

}  // namespace
