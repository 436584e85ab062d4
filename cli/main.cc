// The `dnd` command: one binary with a table of subcommands.
#include <cstdio>
#include <exception>
#include <string>
#include <vector>

#include "cli/command_table.h"
#include "util/error.h"
#include "util/provenance.h"

namespace {

void PrintHelp() {
  std::printf(
      "dnd: dataset preparation and benchmarks for dense depth in crowded indoor scenes\n\n");
  std::printf("usage: dnd COMMAND [options]   (dnd COMMAND --help for a command's options)\n\n");
  std::printf("commands:\n");
  for (const dnd::CommandEntry& entry : dnd::CommandTable()) {
    std::printf("  %-16s %s\n", entry.name, entry.summary);
  }
  std::vector<std::string> missing;
  for (const std::string& name : dnd::ReservedCommandNames()) {
    if (dnd::FindCommand(name) == nullptr) missing.push_back(name);
  }
  if (!missing.empty()) {
    std::printf("\nnot in this build (not implemented yet, or their libraries were not built):\n ");
    for (const std::string& name : missing) std::printf(" %s", name.c_str());
    std::printf("\n");
  }
}

}  // namespace

int main(int argc, char** argv) {
  dnd::SetProcessCommandLine(argc, argv);
  std::vector<std::string> args(argv + 1, argv + argc);
  if (args.empty() || args[0] == "help" || args[0] == "--help" || args[0] == "-h") {
    if (args.size() >= 2) {
      // "dnd help NAME" is "dnd NAME --help".
      std::string name = args[1];
      if (args.size() >= 3 && dnd::FindCommand(name + " " + args[2]) != nullptr) {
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
  if (args.size() >= 2 && dnd::FindCommand(args[0] + " " + args[1]) != nullptr) {
    name = args[0] + " " + args[1];
    consumed = 2;
  }
  const dnd::CommandEntry* entry = dnd::FindCommand(name);
  if (entry == nullptr || entry->run == nullptr) {
    bool reserved = false;
    for (const std::string& r : dnd::ReservedCommandNames()) {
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
  } catch (const dnd::Error& error) {
    std::fprintf(stderr, "error: %s\n", error.what());
  } catch (const std::exception& error) {
    std::fprintf(stderr, "error: %s: %s\n", name.c_str(), error.what());
  } catch (...) {
    std::fprintf(stderr, "error: %s: unknown failure\n", name.c_str());
  }
  return 1;
}
