// The `dnd` command: one binary with a table of subcommands (cli/dnd_main.cc).
#include <string>
#include <vector>

#include "cli/dnd_main.h"
#include "util/provenance.h"

int main(int argc, char** argv) {
  dnd::SetProcessCommandLine(argc, argv);
  return dnd::RunDnd(std::vector<std::string>(argv + 1, argv + argc));
}
