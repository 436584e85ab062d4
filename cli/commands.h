// Entry points of the `dnd` subcommands. Each takes the subcommand's own arguments (after
// "dnd NAME") and returns the process exit code; bad input throws dnd::Error, which main()
// prints as one line "error: <message>" with exit code 1.
//
// Adding a command: write cli/NAME_command.cc and add one line to cli/commands.table. A command
// is compiled in only when its file and the libraries it names are built (cli/CMakeLists.txt).
#pragma once

#include <string>
#include <vector>

namespace dnd {

using CommandArgs = std::vector<std::string>;

// `dnd version`, always built.
int RunVersionCommand(const CommandArgs& args);
// The commands of cli/commands.table (declared whether built or not).
#include "cli/generated/command_declarations.inc"

// Runs another subcommand by name in this process (the demo chains stages this way).
// Returns its exit code; throws dnd::Error when the command is not in this build.
int RunCommandByName(const std::string& name, const CommandArgs& args);

// Returns true when the named subcommand is compiled into this build.
bool HasCommand(const std::string& name);

}  // namespace dnd
