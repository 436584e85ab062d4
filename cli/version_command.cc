#include <cstdio>

#include "cli/commands.h"
#include "util/option_parser.h"
#include "util/version.h"

namespace dnd {

int RunVersionCommand(const CommandArgs& args) {
  OptionParser parser("dnd version",
                      "Print the suite's version and the git commit it was built from.");
  if (!parser.Parse(args)) return 0;
  std::printf("dnd %s (git %s)\n", DndVersion().c_str(), DndGitHash().c_str());
#ifdef DND_WITH_TORCH_BUILD
  std::printf("model: LibTorch built in\n");
#else
  std::printf("model: not built (no LibTorch)\n");
#endif
  return 0;
}

}  // namespace dnd
