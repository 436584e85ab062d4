// The table of `dnd` subcommands, in COLMAP's style: a name, a one-line summary, a function.
#pragma once

#include <string>
#include <vector>

#include "cli/commands.h"

namespace dnd {

// One subcommand; names may have two words ("ingest kapture").
struct CommandEntry {
  const char* name;
  const char* summary;
  int (*run)(const CommandArgs& args);
};

// Returns the commands compiled into this build.
const std::vector<CommandEntry>& CommandTable();

// Returns every command name the suite defines, built or not.
const std::vector<std::string>& ReservedCommandNames();

// Returns the entry for `name`, or null.
const CommandEntry* FindCommand(const std::string& name);

}  // namespace dnd
