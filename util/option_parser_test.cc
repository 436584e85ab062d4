// Tests of the option parser: binding, choices, defaults in --help, required marks, aliases.
#include "util/option_parser.h"

#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "util/error.h"

namespace dnd {
namespace {

// Returns how often `needle` occurs in `text`.
size_t Count(const std::string& text, const std::string& needle) {
  size_t count = 0;
  for (size_t at = text.find(needle); at != std::string::npos; at = text.find(needle, at + 1)) {
    ++count;
  }
  return count;
}

TEST(OptionParser, BindsValuesAndRejectsBadInput) {
  std::string out;
  int64_t frames = 10;
  double fps = 10;
  bool flag = false;
  std::string positional;
  OptionParser parser("dnd x", "test");
  parser.AddPositional("SPLIT", &positional, "split");
  parser.AddString("out", &out, "output", true);
  parser.AddInt("frames", &frames, "frames");
  parser.AddDouble("fps", &fps, "fps");
  parser.AddFlag("fast", &flag, "fast");
  EXPECT_TRUE(parser.Parse({"S", "--out", "o", "--frames=12", "--fps", "2.5", "--fast"}));
  EXPECT_EQ(positional, "S");
  EXPECT_EQ(out, "o");
  EXPECT_EQ(frames, 12);
  EXPECT_DOUBLE_EQ(fps, 2.5);
  EXPECT_TRUE(flag);
  EXPECT_EQ(parser.Values().at("frames"), "12");
  OptionParser strict("dnd x", "test");
  int64_t n = 0;
  strict.AddInt("n", &n, "n");
  EXPECT_THROW(strict.Parse({"--n", "abc"}), Error);
  EXPECT_THROW(strict.Parse({"--unknown", "1"}), Error);
  EXPECT_THROW(strict.Parse({"--n"}), Error);
  OptionParser required("dnd x", "test");
  required.AddString("out", &out, "output", true);
  EXPECT_THROW(required.Parse(std::vector<std::string>{}), Error);
  EXPECT_NE(parser.Help().find("--frames VALUE"), std::string::npos);
}

TEST(OptionParser, ChoiceListsItsValuesAndRejectsOthers) {
  std::string mode = "auto";
  std::string unset;
  OptionParser parser("dnd x", "test");
  parser.AddChoice("mode", &mode, {"auto", "instance", "binary"}, "Mask kind.");
  parser.AddChoice("clip", &unset, {"none", "gt_range"}, "Override.");
  EXPECT_NE(parser.Help().find("--mode auto|instance|binary"), std::string::npos) << parser.Help();
  EXPECT_TRUE(parser.Parse({"--mode", "binary"}));
  EXPECT_EQ(mode, "binary");
  EXPECT_EQ(unset, "");
  try {
    parser.Parse({"--mode=instances"});
    FAIL() << "expected an error";
  } catch (const Error& error) {
    const std::string message = error.what();
    EXPECT_EQ(message, "--mode: 'instances' is not one of auto, instance, binary");
  }
  EXPECT_EQ(mode, "binary");
}

TEST(OptionParser, HelpPrintsEachDefaultOnceAndMarksRequired) {
  int pixels = 20;
  double fps = 2.5;
  std::string out;
  std::string split;
  std::string extra;
  OptionParser parser("dnd x", "test");
  parser.AddPositional("SPLIT", &split, "split");
  parser.AddPositional("EXTRA", &extra, "extra", false);
  parser.AddInt("min-person-pixels", &pixels, "Valid person pixels.");
  parser.AddDouble("fps", &fps, "Frames per second.");
  parser.AddString("out", &out, "Output.", true);
  const std::string help = parser.Help();
  EXPECT_EQ(Count(help, "default"), 2u) << help;
  EXPECT_NE(help.find("Valid person pixels. [default: 20]"), std::string::npos) << help;
  EXPECT_NE(help.find("Frames per second. [default: 2.5]"), std::string::npos) << help;
  EXPECT_NE(help.find("--out VALUE  (required)"), std::string::npos) << help;
  EXPECT_NE(help.find("SPLIT  (required)"), std::string::npos) << help;
  EXPECT_NE(help.find("EXTRA  (optional)"), std::string::npos) << help;
  EXPECT_EQ(Count(help, "(required)"), 2u) << help;
}

TEST(OptionParser, DeprecatedAliasWarnsOnceAndKeepsWorking) {
  int frames = 0;
  bool quiet = false;
  OptionParser parser("dnd x", "test");
  parser.AddInt("limit-frames", &frames, "Cap.");
  parser.AddFlag("quiet", &quiet, "Quiet.");
  parser.AddAlias("max-frames", "limit-frames");
  parser.AddAlias("silent", "quiet");
  EXPECT_THROW(parser.AddAlias("other", "no-such-option"), Error);
  EXPECT_THROW(parser.AddAlias("quiet", "limit-frames"), Error);
  testing::internal::CaptureStderr();
  EXPECT_TRUE(parser.Parse({"--max-frames", "7", "--silent"}));
  const std::string warnings = testing::internal::GetCapturedStderr();
  EXPECT_EQ(frames, 7);
  EXPECT_TRUE(quiet);
  EXPECT_EQ(warnings,
            "warning: --max-frames is deprecated, use --limit-frames\n"
            "warning: --silent is deprecated, use --quiet\n");
  testing::internal::CaptureStderr();
  EXPECT_TRUE(parser.Parse({"--max-frames=9"}));
  EXPECT_EQ(testing::internal::GetCapturedStderr(),
            "warning: --max-frames is deprecated, use --limit-frames\n");
  EXPECT_EQ(frames, 9);
  // The new name is silent; the help names the old one; provenance records the new name.
  testing::internal::CaptureStderr();
  EXPECT_TRUE(parser.Parse({"--limit-frames", "3"}));
  EXPECT_EQ(testing::internal::GetCapturedStderr(), "");
  EXPECT_NE(parser.Help().find("--limit-frames VALUE  (was --max-frames, deprecated)"),
            std::string::npos)
      << parser.Help();
  EXPECT_EQ(parser.Values().count("max-frames"), 0u);
  EXPECT_EQ(parser.Values().at("limit-frames"), "3");
}

}  // namespace
}  // namespace dnd
