#include "cli/command_table.h"

#include "util/error.h"

namespace dnd {

const std::vector<CommandEntry>& CommandTable() {
  static const std::vector<CommandEntry> table = {
      {"help", "List the commands, or show one command's --help.", nullptr},
      {"version", "Print the suite's version, git hash and library versions.", RunVersionCommand},
#include "cli/generated/command_entries.inc"
  };
  return table;
}

const std::vector<std::string>& ReservedCommandNames() {
  static const std::vector<std::string> names = {
#include "cli/generated/command_names.inc"
  };
  return names;
}

const CommandEntry* FindCommand(const std::string& name) {
  for (const CommandEntry& entry : CommandTable()) {
    if (name == entry.name) return &entry;
  }
  return nullptr;
}

bool HasCommand(const std::string& name) {
  const CommandEntry* entry = FindCommand(name);
  return entry != nullptr && entry->run != nullptr;
}

int RunCommandByName(const std::string& name, const CommandArgs& args) {
  const CommandEntry* entry = FindCommand(name);
  if (entry == nullptr || entry->run == nullptr) {
    Fail("command '", name, "' is not part of this build");
  }
  return entry->run(args);
}

}  // namespace dnd
