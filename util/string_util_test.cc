#include "util/string_util.h"

#include <gtest/gtest.h>

#include <clocale>
#include <cstdint>
#include <limits>
#include <optional>
#include <string>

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

TEST(StringUtil, ParsesIntegersWithFromChars) {
  EXPECT_EQ(ParseInt64("-42").value(), -42);
  EXPECT_EQ(ParseInt64("+42").value(), 42);
  EXPECT_EQ(ParseInt64(" 7\r\n").value(), 7);
  EXPECT_EQ(ParseInt64("9223372036854775807").value(), std::numeric_limits<int64_t>::max());
  EXPECT_EQ(ParseInt64("-9223372036854775808").value(), std::numeric_limits<int64_t>::min());
  for (const char* bad : {"9223372036854775808", "+-1", "+", "-", "1.0", "1e3", "0x10", "1 2",
                          "--1", " "}) {
    EXPECT_FALSE(ParseInt64(bad).has_value()) << bad;
  }
}

TEST(StringUtil, ParsesOnlyDecimalDoubles) {
  EXPECT_DOUBLE_EQ(ParseDouble("-0.03").value(), -0.03);
  EXPECT_DOUBLE_EQ(ParseDouble("+2.5").value(), 2.5);
  EXPECT_DOUBLE_EQ(ParseDouble(".5").value(), 0.5);
  EXPECT_DOUBLE_EQ(ParseDouble("-.5").value(), -0.5);
  EXPECT_DOUBLE_EQ(ParseDouble("5.").value(), 5.0);
  EXPECT_DOUBLE_EQ(ParseDouble("1E3").value(), 1000.0);
  EXPECT_EQ(ParseDouble("0.1").value(), 0.1);  // correctly rounded, as strtod
  EXPECT_EQ(ParseDouble("1e-310").value(), 1e-310);  // subnormal
  EXPECT_EQ(ParseDouble("1.7976931348623157e308").value(), std::numeric_limits<double>::max());
  // strtod takes these; they are not decimal numbers.
  for (const char* bad : {"nan", "NaN", "-nan", "inf", "-inf", "+inf", "infinity", "0x1p3",
                          "0x10", "1e", "e3", ".", "-", "+", "+-1", "1,5", "1.5f", "1e400",
                          "-1e400", "1e-400", ""}) {
    EXPECT_FALSE(ParseDouble(bad).has_value()) << bad;
  }
}

TEST(StringUtil, NumberParsingIgnoresTheLocale) {
  // A locale with a decimal comma makes strtod read "1.5" as 1; from_chars never looks at it.
  const std::string previous = std::setlocale(LC_NUMERIC, nullptr);
  bool switched = false;
  for (const char* name : {"de_DE.UTF-8", "de_DE.utf8", "fr_FR.UTF-8", "fr_FR.utf8"}) {
    if (std::setlocale(LC_NUMERIC, name) != nullptr) {
      switched = true;
      break;
    }
  }
  const std::optional<double> value = ParseDouble("1.5");
  const std::optional<double> comma = ParseDouble("1,5");
  std::setlocale(LC_NUMERIC, previous.c_str());
  EXPECT_EQ(value, 1.5);
  EXPECT_FALSE(comma.has_value());
  if (!switched) GTEST_SKIP() << "no locale with a decimal comma on this machine (only C)";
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
