#include "util/string_util.h"

#include <gtest/gtest.h>

namespace dnd {
namespace {

TEST(StringUtil, TrimAndSplitHandleRealFileQuirks) {
  EXPECT_EQ(Trim("  a b \r\n"), "a b");
  const auto fields = SplitAndTrim(" 1555399760151000, rig ,  -0.03 ,", ',');
  ASSERT_EQ(fields.size(), 4u);
  EXPECT_EQ(fields[0], "1555399760151000");
  EXPECT_EQ(fields[1], "rig");
  EXPECT_EQ(fields[2], "-0.03");
  EXPECT_EQ(fields[3], "");
  EXPECT_EQ(SplitWhitespace("  a\t b  c ").size(), 3u);
}

TEST(StringUtil, ParsesNumbersStrictly) {
  EXPECT_EQ(ParseInt64("1555399760151000").value(), 1555399760151000LL);
  EXPECT_FALSE(ParseInt64("12x").has_value());
  EXPECT_FALSE(ParseInt64("").has_value());
  EXPECT_FALSE(ParseInt64("99999999999999999999").has_value());
  EXPECT_DOUBLE_EQ(ParseDouble(" 1.5e-3 ").value(), 1.5e-3);
  EXPECT_FALSE(ParseDouble("1.5.2").has_value());
}

TEST(StringUtil, DecimalSecondsToNanosecondsIsExact) {
  // A double cannot hold 1305031102.175304 exactly; the parser must not round-trip through one.
  EXPECT_EQ(ParseDecimalToNanoseconds("1305031102.175304", 1000000000).value(),
            1305031102175304000LL);
  EXPECT_EQ(ParseDecimalToNanoseconds("1311868164.3634", 1000000000).value(),
            1311868164363400000LL);
  EXPECT_EQ(ParseDecimalToNanoseconds("0.000000001", 1000000000).value(), 1);
  EXPECT_EQ(ParseDecimalToNanoseconds("-1.5", 1000000000).value(), -1500000000LL);
  // Microseconds (M1X) to ns.
  EXPECT_EQ(ParseDecimalToNanoseconds("1555399760151000", 1000).value(), 1555399760151000000LL);
  // Sub-nanosecond digits must be zero.
  EXPECT_FALSE(ParseDecimalToNanoseconds("1.0000000001", 1000000000).has_value());
  EXPECT_TRUE(ParseDecimalToNanoseconds("1.0000000000", 1000000000).has_value());
  EXPECT_FALSE(ParseDecimalToNanoseconds("1e9", 1000000000).has_value());
  EXPECT_FALSE(ParseDecimalToNanoseconds("99999999999", 1000000000).has_value());
}

TEST(StringUtil, FormatsNanosecondsAsSeconds) {
  EXPECT_EQ(FormatNanosecondsAsSeconds(1305031102175304000LL, 6), "1305031102.175304");
  EXPECT_EQ(FormatNanosecondsAsSeconds(5, 9), "0.000000005");
  EXPECT_EQ(FormatNanosecondsAsSeconds(-1500000000LL, 1), "-1.5");
}

}  // namespace
}  // namespace dnd
