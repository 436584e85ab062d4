// Runs the built `dnd` binary: exit codes and the one-line error contract.
#include <gtest/gtest.h>

#include <sys/wait.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <string>

namespace {

struct Result {
  int exit_code;
  std::string output;
};

Result RunDnd(const std::string& args) {
  const std::string command = std::string(DND_BINARY_DIR) + "/bin/dnd " + args + " 2>&1";
  FILE* pipe = popen(command.c_str(), "r");
  std::string output;
  std::array<char, 4096> buffer;
  size_t n;
  while ((n = fread(buffer.data(), 1, buffer.size(), pipe)) > 0) output.append(buffer.data(), n);
  const int status = pclose(pipe);
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, output};
}

TEST(Cli, HelpAndVersionSucceed) {
  const Result help = RunDnd("help");
  EXPECT_EQ(help.exit_code, 0);
  EXPECT_NE(help.output.find("validate"), std::string::npos);
  const Result version = RunDnd("version");
  EXPECT_EQ(version.exit_code, 0);
  EXPECT_NE(version.output.find("dnd "), std::string::npos);
  EXPECT_EQ(RunDnd("validate --help").exit_code, 0);
  EXPECT_NE(RunDnd("help validate").output.find("--require"), std::string::npos);
}

TEST(Cli, BadInputGivesOneErrorLineAndExitOne) {
  for (const std::string args : {"validate /nonexistent/split", "no-such-command",
                                 "validate --require bogus /tmp", "validate"}) {
    const Result result = RunDnd(args);
    EXPECT_EQ(result.exit_code, 1) << args;
    EXPECT_EQ(result.output.rfind("error: ", 0) == 0 ||
                  result.output.find("\nerror: ") != std::string::npos,
              true)
        << args << " -> " << result.output;
    EXPECT_EQ(result.output.find("terminate called"), std::string::npos);
    EXPECT_EQ(result.output.find("Aborted"), std::string::npos);
  }
  const Result unknown_option = RunDnd("version --frobnicate");
  EXPECT_EQ(unknown_option.exit_code, 1);
  EXPECT_EQ(unknown_option.output, "error: unknown option --frobnicate (see --help)\n");
}

}  // namespace
