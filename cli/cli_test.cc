// Runs the built `dnd` binary: exit codes and the one-line error contract.
#include <gtest/gtest.h>

#include <sys/wait.h>

#include <algorithm>
#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "cli/command_table.h"
#include "cli/dnd_main.h"
#include "cli/dnd_process_testing.h"
#ifdef DND_CLI_TEST_HAS_BENCH
#include "benchmark/bench_registry.h"
#endif
#include "util/string_util.h"

namespace {

TEST(Cli, HelpAndVersionSucceed) {
  const dnd::testing_dnd::RunResult help = dnd::testing_dnd::RunDndWords("help");
  EXPECT_EQ(help.exit_code, 0);
  EXPECT_NE(help.out.find("validate"), std::string::npos);
  const dnd::testing_dnd::RunResult version = dnd::testing_dnd::RunDndWords("version");
  EXPECT_EQ(version.exit_code, 0);
  EXPECT_NE(version.out.find("dnd "), std::string::npos);
  // The model-only build (util, pack, model) has no validate: `dnd help` lists it as not built.
  if (!dnd::HasCommand("validate")) return;
  EXPECT_EQ(dnd::testing_dnd::RunDndWords("validate --help").exit_code, 0);
  EXPECT_NE(dnd::testing_dnd::RunDndWords("help validate").out.find("--require"),
            std::string::npos);
}

TEST(Cli, BadInputGivesOneErrorLineAndExitOne) {
  for (const std::string args : {"validate /nonexistent/split", "no-such-command",
                                 "validate --require bogus /tmp", "validate"}) {
    const dnd::testing_dnd::RunResult result = dnd::testing_dnd::RunDndWords(args);
    EXPECT_EQ(result.exit_code, 1) << args;
    EXPECT_EQ(
        result.out.rfind("error: ", 0) == 0 || result.out.find("\nerror: ") != std::string::npos,
        true)
        << args << " -> " << result.out;
    EXPECT_EQ(result.out.find("terminate called"), std::string::npos);
    EXPECT_EQ(result.out.find("Aborted"), std::string::npos);
  }
  const dnd::testing_dnd::RunResult unknown_option =
      dnd::testing_dnd::RunDndWords("version --frobnicate");
  EXPECT_EQ(unknown_option.exit_code, 1);
  EXPECT_EQ(unknown_option.out, "error: unknown option --frobnicate (see --help)\n");
}

// Returns the lines of `text` that start with `prefix`.
std::vector<std::string> LinesStartingWith(const std::string& text, const std::string& prefix) {
  std::vector<std::string> lines;
  std::istringstream stream(text);
  for (std::string line; std::getline(stream, line);) {
    if (line.rfind(prefix, 0) == 0) lines.push_back(line);
  }
  return lines;
}

// Runs `dnd ARGS` in this process (as the binary does, without its start-up cost) and returns
// the exit code, stdout and stderr.
struct InProcessResult {
  int exit_code;
  std::string out;
  std::string err;
};
InProcessResult RunInProcess(const std::vector<std::string>& args) {
  testing::internal::CaptureStdout();
  testing::internal::CaptureStderr();
  const int exit_code = dnd::RunDnd(args);
  std::fflush(stdout);
  std::fflush(stderr);
  InProcessResult result{exit_code, testing::internal::GetCapturedStdout(), ""};
  result.err = testing::internal::GetCapturedStderr();
  return result;
}

// Every built command (and every benchmark of `dnd bench`): --help exits 0 and names each default
// once; a bad flag is exactly one error line and exit 1.
TEST(Cli, EveryCommandHasHelpAndRejectsABadFlagInOneLine) {
  std::vector<std::string> names;
  for (const dnd::CommandEntry& entry : dnd::CommandTable()) {
    if (entry.run != nullptr) names.push_back(entry.name);
  }
#ifdef DND_CLI_TEST_HAS_BENCH
  for (const dnd::BenchEntry& entry : dnd::BenchTable()) {
    names.push_back(std::string("bench ") + entry.name);
  }
#endif
  ASSERT_GE(names.size(), 2u);
  for (const std::string& name : names) {
    std::vector<std::string> args = dnd::SplitWhitespace(name);
    args.push_back("--help");
    const InProcessResult help = RunInProcess(args);
    EXPECT_EQ(help.exit_code, 0) << name << ": " << help.err;
    EXPECT_EQ(help.err, "") << name;
    EXPECT_EQ(help.out.rfind("usage: dnd " + name, 0), 0u) << name << ": " << help.out;
    // The parser prints each default once: no help text repeats it.
    for (const std::string& line : LinesStartingWith(help.out, "      ")) {
      EXPECT_FALSE(line.find("[default: ") != std::string::npos &&
                   line.find("(default") != std::string::npos)
          << name << ": " << line;
    }
    args.back() = "--no-such-flag";
    const InProcessResult bad = RunInProcess(args);
    EXPECT_EQ(bad.exit_code, 1) << name;
    EXPECT_EQ(bad.out, "") << name;
    EXPECT_EQ(bad.err, "error: unknown option --no-such-flag (see --help)\n") << name;
  }
}

// cli/commands.table is the one list of commands: the reserved names are exactly its names, in
// its order, and every built command (help and version aside) is one of them.
TEST(Cli, CommandTableFileIsTheListOfCommands) {
  std::ifstream table(std::string(DND_SOURCE_DIR) + "/cli/commands.table");
  ASSERT_TRUE(table.good());
  std::vector<std::string> names;
  std::string line;
  while (std::getline(table, line)) {
    const std::string trimmed(dnd::Trim(line));
    if (trimmed.empty() || trimmed[0] == '#') continue;
    names.emplace_back(dnd::Trim(trimmed.substr(0, trimmed.find('|'))));
  }
  EXPECT_EQ(names, dnd::ReservedCommandNames());
  for (const dnd::CommandEntry& entry : dnd::CommandTable()) {
    const std::string name = entry.name;
    if (name == "help" || name == "version") continue;
    EXPECT_NE(std::find(names.begin(), names.end(), name), names.end()) << name;
  }
}

TEST(Cli, GroupWithoutNameListsItsCommands) {
  std::vector<std::string> sources;
  for (const dnd::CommandEntry& entry : dnd::CommandTable()) {
    const std::string name = entry.name;
    if (name.rfind("ingest ", 0) == 0) sources.push_back(name.substr(7));
  }
  if (sources.empty()) GTEST_SKIP() << "no ingest command in this build";
  const InProcessResult bare = RunInProcess({"ingest"});
  EXPECT_EQ(bare.exit_code, 1);
  EXPECT_EQ(bare.out, "");
  EXPECT_EQ(bare.err.rfind("error: dnd ingest needs one of: ", 0), 0u) << bare.err;
  EXPECT_EQ(bare.err.find('\n'), bare.err.size() - 1) << bare.err;
  const InProcessResult bogus = RunInProcess({"ingest", "bogus"});
  EXPECT_EQ(bogus.exit_code, 1);
  EXPECT_EQ(bogus.err.rfind("error: dnd ingest 'bogus' is not one of: ", 0), 0u) << bogus.err;
  const InProcessResult help = RunInProcess({"ingest", "--help"});
  EXPECT_EQ(help.exit_code, 0);
  EXPECT_EQ(RunInProcess({"help", "ingest"}).out, help.out);
  for (const std::string& source : sources) {
    EXPECT_NE(bare.err.find(source), std::string::npos) << source << ": " << bare.err;
    EXPECT_NE(help.out.find("ingest " + source), std::string::npos) << help.out;
  }
}

TEST(Cli, ChoiceAndDeprecatedAliasOnARealCommand) {
  if (dnd::FindCommand("sparsify") == nullptr) GTEST_SKIP() << "no sparsify in this build";
  const InProcessResult help = RunInProcess({"sparsify", "--help"});
  EXPECT_NE(help.out.find("--format tiff|exr|png16|npy"), std::string::npos) << help.out;
  EXPECT_NE(help.out.find("(was --variant, deprecated)"), std::string::npos) << help.out;
  const InProcessResult choice = RunInProcess({"sparsify", "--format", "jpeg"});
  EXPECT_EQ(choice.exit_code, 1);
  EXPECT_EQ(choice.err, "error: --format: 'jpeg' is not one of tiff, exr, png16, npy\n");
  const InProcessResult old = RunInProcess(
      {"sparsify", "--split", "/nonexistent/split", "--uniform", "5", "--variant", "v5"});
  EXPECT_EQ(old.exit_code, 1);
  EXPECT_EQ(old.err.rfind("warning: --variant is deprecated, use --sparse-variant\nerror: ", 0), 0u)
      << old.err;
  EXPECT_EQ(LinesStartingWith(old.err, "error: ").size(), 1u) << old.err;
}

}  // namespace
