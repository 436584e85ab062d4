#include "ingest/colmap/colmap_runner.h"

#include <gtest/gtest.h>

#include <filesystem>

#include "util/error.h"
#include "util/file_util.h"

namespace dnd {
namespace {

namespace fs = std::filesystem;

TEST(ColmapRunner, MissingBinaryGivesAClearError) {
  try {
    ProbeColmap("/nonexistent/colmap");
    FAIL() << "expected an error";
  } catch (const Error& error) {
    EXPECT_NE(std::string(error.what()).find("COLMAP not found"), std::string::npos)
        << error.what();
  }
  ColmapRunnerOptions options;
  options.matcher = "nearest";
  EXPECT_THROW(options.Check(), Error);
}

TEST(ColmapRunner, FailedStepIsOneLinePointingToItsLog) {
  ColmapInfo info;
  try {
    info = ProbeColmap("colmap");
  } catch (const Error& error) {
    GTEST_SKIP() << "no COLMAP on this machine: " << error.what();
  }
  EXPECT_FALSE(info.version.empty());
  const fs::path dir = fs::path(DND_BINARY_DIR) / "test_tmp" / "colmap_runner";
  fs::remove_all(dir);
  std::vector<std::string> commands;
  try {
    RunColmapStep(
        "colmap",
        {"point_triangulator", "--database_path", (dir / "missing.db").string(), "--image_path",
         dir.string(), "--input_path", (dir / "none").string(), "--output_path", dir.string()},
        dir / "logs" / "point_triangulator.log", false, &commands);
    FAIL() << "expected an error";
  } catch (const Error& error) {
    const std::string message = error.what();
    EXPECT_NE(message.find("point_triangulator"), std::string::npos) << message;
    // One line that points to the log, which starts with the command line.
    EXPECT_EQ(message.find('\n'), std::string::npos) << message;
    const fs::path log = dir / "logs" / "point_triangulator.log";
    EXPECT_NE(message.find(log.string()), std::string::npos) << message;
    const std::string text = ReadFileToString(log);
    EXPECT_EQ(text.rfind("$ colmap point_triangulator", 0), 0u) << text;
  }
  ASSERT_EQ(commands.size(), 1u);
  EXPECT_EQ(commands[0].rfind("colmap point_triangulator", 0), 0u);
}

TEST(ColmapRunner, PathsWithSpacesQuotesDollarParensAndALeadingDashReachColmapIntact) {
  try {
    ProbeColmap("colmap");
  } catch (const Error& error) {
    GTEST_SKIP() << "no COLMAP on this machine: " << error.what();
  }
  // Through a shell this folder name would split at the spaces, lose its quotes and run the
  // $() and backquotes (creating `pwned`); COLMAP gets it as one argument.
  const fs::path base = fs::path(DND_BINARY_DIR) / "test_tmp" / "colmap_runner_paths";
  fs::remove_all(base);
  const fs::path dir = base / "-n a b 'q' \"dq\" $(touch pwned) `touch pwned` ; touch pwned";
  fs::create_directories(dir);
  const fs::path cwd = fs::current_path();
  fs::current_path(base);
  std::vector<std::string> commands;
  RunColmapStep("colmap", {"database_creator", "--database_path", (dir / "database.db").string()},
                dir / "logs" / "database_creator.log", false, &commands);
  fs::current_path(cwd);
  EXPECT_GT(fs::file_size(dir / "database.db"), 0u);
  EXPECT_FALSE(fs::exists(base / "pwned"));
  std::vector<std::string> made;
  for (const fs::directory_entry& entry : fs::directory_iterator(base)) {
    made.push_back(entry.path().filename().string());
  }
  EXPECT_EQ(made, std::vector<std::string>{dir.filename().string()});
  ASSERT_EQ(commands.size(), 1u);
  EXPECT_EQ(commands[0].rfind("colmap database_creator --database_path '", 0), 0u) << commands[0];
  fs::remove_all(base);
}

}  // namespace
}  // namespace dnd
