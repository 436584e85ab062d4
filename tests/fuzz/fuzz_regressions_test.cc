// Replays every input under tests/fuzz/regressions/<target>/ through its fuzz target (the
// readers' findings under `make fuzz`): each must end in dnd::Error or succeed, never in another
// exception; under the ASan CI build also without a sanitizer report.
#include <gtest/gtest.h>

#include <filesystem>
#include <set>
#include <string>
#include <vector>

#include "tests/fuzz/fuzz_targets.h"
#include "util/file_util.h"
#include "util/string_util.h"

namespace dnd::fuzz {
namespace {
namespace fs = std::filesystem;

TEST(FuzzTargets, TableMatchesTheHarnessesCMakeBuilds) {
  std::vector<std::string> names;
  for (const FuzzTarget& target : FuzzTargets()) names.push_back(target.name);
  EXPECT_EQ(Join(names, ","), DND_FUZZ_TARGET_NAMES);
  EXPECT_EQ(FindFuzzTarget("no_such_target"), nullptr);
}

TEST(FuzzTargets, SectionsSplitAndJoin) {
  const std::string joined = JoinFuzzSections({"a", "", "c"});
  const auto* data = reinterpret_cast<const uint8_t*>(joined.data());
  EXPECT_EQ(SplitFuzzSections(data, joined.size(), 3), (std::vector<std::string>{"a", "", "c"}));
  EXPECT_EQ(SplitFuzzSections(data, joined.size(), 4),
            (std::vector<std::string>{"a", "", "c", ""}));
  const std::vector<std::string> two = SplitFuzzSections(data, joined.size(), 2);
  EXPECT_EQ(two[0], "a");
  EXPECT_EQ(two[1], std::string(kFuzzSectionSeparator) + "c");
}

TEST(FuzzRegressions, EveryInputEndsInAOneLineErrorOrSucceeds) {
  const fs::path root = DND_FUZZ_REGRESSIONS_DIR;
  ASSERT_TRUE(fs::is_directory(root)) << root;
  int replayed = 0;
  for (const fs::directory_entry& dir : fs::directory_iterator(root)) {
    if (!dir.is_directory()) continue;
    const FuzzTarget* target = FindFuzzTarget(dir.path().filename().string());
    ASSERT_NE(target, nullptr) << dir.path() << " does not name a fuzz target";
    for (const fs::directory_entry& input : fs::directory_iterator(dir.path())) {
      const std::string bytes = ReadFileToString(input.path());
      SCOPED_TRACE(input.path().string());
      EXPECT_NO_THROW(target->run(reinterpret_cast<const uint8_t*>(bytes.data()), bytes.size()));
      ++replayed;
    }
  }
  RecordProperty("replayed", replayed);
}

}  // namespace
}  // namespace dnd::fuzz
