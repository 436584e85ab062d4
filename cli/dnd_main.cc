#include "cli/dnd_main.h"

#include <cstdio>
#include <exception>
#include <string>
#include <vector>

#include "cli/command_table.h"
#include "util/error.h"

namespace dnd {

namespace {

void PrintHelp() {
  std::printf(
      "dnd: dataset preparation and benchmarks for dense depth in crowded indoor scenes\n\n");
  std::printf("usage: dnd COMMAND [options]   (dnd COMMAND --help for a command's options)\n\n");
  std::printf("commands:\n");
  for (const CommandEntry& entry : CommandTable()) {
    std::printf("  %-16s %s\n", entry.name, entry.summary);
  }
  std::vector<std::string> missing;
  for (const std::string& name : ReservedCommandNames()) {
    if (FindCommand(name) == nullptr) missing.push_back(name);
  }
  if (!missing.empty()) {
    std::printf("\nnot in this build (not implemented yet, or their libraries were not built):\n ");
    for (const std::string& name : missing) std::printf(" %s", name.c_str());
    std::printf("\n");
  }
}

// Returns the built commands "GROUP NAME" (e.g. the sources of "ingest"), or none.
std::vector<const CommandEntry*> GroupCommands(const std::string& group) {
  std::vector<const CommandEntry*> members;
  for (const CommandEntry& entry : CommandTable()) {
    if (std::string(entry.name).rfind(group + " ", 0) == 0 && entry.run != nullptr) {
      members.push_back(&entry);
    }
  }
  return members;
}

// Returns the second words of the commands "GROUP ..." the suite defines but this build lacks.
std::vector<std::string> MissingGroupCommands(const std::string& group) {
  std::vector<std::string> missing;
  for (const std::string& name : ReservedCommandNames()) {
    if (name.rfind(group + " ", 0) == 0 && FindCommand(name) == nullptr) {
      missing.push_back(name.substr(group.size() + 1));
    }
  }
  return missing;
}

// "dnd ingest" and "dnd ingest --help": lists the built sources of a two-word group.
void PrintGroupHelp(const std::string& group, const std::vector<const CommandEntry*>& members) {
  std::printf("usage: dnd %s NAME [options]   (dnd %s NAME --help)\n\n", group.c_str(),
              group.c_str());
  for (const CommandEntry* entry : members) {
    std::printf("  %-16s %s\n", entry->name, entry->summary);
  }
  const std::vector<std::string> missing = MissingGroupCommands(group);
  if (!missing.empty()) {
    std::printf("\nnot in this build:");
    for (const std::string& name : missing) std::printf(" %s", name.c_str());
    std::printf("\n");
  }
}

// Returns the one error line for "dnd GROUP" without a valid NAME, listing the built names.
std::string GroupError(const std::string& group, const std::string& given,
                       const std::vector<const CommandEntry*>& members) {
  std::string names;
  for (const CommandEntry* entry : members) {
    names += (names.empty() ? "" : ", ") + std::string(entry->name).substr(group.size() + 1);
  }
  const std::string what = given.empty() ? "needs one of" : "'" + given + "' is not one of";
  return "dnd " + group + " " + what + ": " + names + " (see dnd " + group + " --help)";
}

}  // namespace

int RunDnd(std::vector<std::string> args) {
  if (args.empty() || args[0] == "help" || args[0] == "--help" || args[0] == "-h") {
    if (args.size() >= 2) {
      // "dnd help NAME" is "dnd NAME --help".
      std::string name = args[1];
      if (args.size() == 2 && !GroupCommands(name).empty()) {
        PrintGroupHelp(name, GroupCommands(name));
        return 0;
      }
      if (args.size() >= 3 && FindCommand(name + " " + args[2]) != nullptr) {
        name += " " + args[2];
      }
      args = {name, "--help"};
    } else {
      PrintHelp();
      return args.empty() ? 1 : 0;
    }
  }
  // Two-word commands ("ingest kapture") take precedence over one-word ones.
  std::string name = args[0];
  size_t consumed = 1;
  if (args.size() >= 2 && FindCommand(args[0] + " " + args[1]) != nullptr) {
    name = args[0] + " " + args[1];
    consumed = 2;
  }
  const CommandEntry* entry = FindCommand(name);
  const std::vector<const CommandEntry*> members = GroupCommands(name);
  if (entry == nullptr && !members.empty()) {
    // "dnd ingest", "dnd ingest --help", "dnd ingest bogus".
    if (args.size() >= 2 && (args[1] == "--help" || args[1] == "-h")) {
      PrintGroupHelp(name, members);
      return 0;
    }
    const std::string given = args.size() >= 2 ? args[1] : "";
    std::fprintf(stderr, "error: %s\n", GroupError(name, given, members).c_str());
    return 1;
  }
  if (entry == nullptr || entry->run == nullptr) {
    bool reserved = false;
    for (const std::string& r : ReservedCommandNames()) {
      if (r == name || r.rfind(name + " ", 0) == 0) reserved = true;
    }
    if (reserved) {
      std::fprintf(stderr,
                   "error: %s: this command is not in this build (not implemented yet or "
                   "its libraries were not built)\n",
                   name.c_str());
    } else {
      std::fprintf(stderr, "error: unknown command '%s' (see dnd help)\n", name.c_str());
    }
    return 1;
  }
  const std::vector<std::string> command_args(args.begin() + static_cast<std::ptrdiff_t>(consumed),
                                              args.end());
  try {
    return entry->run(command_args);
  } catch (const Error& error) {
    std::fprintf(stderr, "error: %s\n", error.what());
  } catch (const std::exception& error) {
    std::fprintf(stderr, "error: %s: %s\n", name.c_str(), error.what());
  } catch (...) {
    std::fprintf(stderr, "error: %s: unknown failure\n", name.c_str());
  }
  return 1;
}

}  // namespace dnd
