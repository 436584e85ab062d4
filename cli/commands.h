// Entry points of the `dnd` subcommands. Each takes the subcommand's own arguments (after
// "dnd NAME") and returns the process exit code; bad input throws dnd::Error, which main()
// prints as one line "error: <message>" with exit code 1.
//
// A command is compiled in only when its file and the libraries it needs are built (see
// cli/CMakeLists.txt); main() then defines DND_HAVE_CMD_<NAME>.
#pragma once

#include <string>
#include <vector>

namespace dnd {

using CommandArgs = std::vector<std::string>;

int RunVersionCommand(const CommandArgs& args);
int RunValidateCommand(const CommandArgs& args);
int RunSynthCommand(const CommandArgs& args);
int RunIngestKaptureCommand(const CommandArgs& args);
int RunIngestTumCommand(const CommandArgs& args);
int RunIngestNyuCommand(const CommandArgs& args);
int RunSubsetCommand(const CommandArgs& args);
int RunSparsifyCommand(const CommandArgs& args);
int RunPackCommand(const CommandArgs& args);
int RunBaselineCommand(const CommandArgs& args);
int RunEvalCommand(const CommandArgs& args);
int RunCompareCommand(const CommandArgs& args);
int RunTrainCommand(const CommandArgs& args);
int RunPredictCommand(const CommandArgs& args);
int RunBenchCommand(const CommandArgs& args);
int RunReportCommand(const CommandArgs& args);
int RunDemoCommand(const CommandArgs& args);
int RunAuditGtCommand(const CommandArgs& args);
int RunAuditSparseCommand(const CommandArgs& args);

// Runs another subcommand by name in this process (the demo chains stages this way).
// Returns its exit code; throws dnd::Error when the command is not in this build.
int RunCommandByName(const std::string& name, const CommandArgs& args);

// Returns true when the named subcommand is compiled into this build.
bool HasCommand(const std::string& name);

}  // namespace dnd
