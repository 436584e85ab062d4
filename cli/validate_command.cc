#include <cstdio>

#include "cli/commands.h"
#include "core_io/split_validation.h"
#include "util/option_parser.h"

namespace dnd {

int RunValidateCommand(const CommandArgs& args) {
  std::string split_dir;
  std::string require;
  bool headers_only = false;
  OptionParser parser("dnd validate SPLIT [--require gt,sparse,mask,pose]",
                      "Check everything later steps rely on; list each problem with its frame "
                      "id. Exit 1 if any problem.");
  parser.AddPositional("SPLIT", &split_dir, "The split folder (holds split.json, frames.jsonl).");
  parser.AddString("require", &require,
                   "Comma list of what every centre frame must have: gt, sparse, mask, pose.");
  parser.AddFlag("headers-only", &headers_only,
                 "Check image sizes from headers only; do not decode every depth map.");
  if (!parser.Parse(args)) return 0;
  ValidationOptions options = ValidationOptions::FromRequireList(require);
  options.check_pixels = !headers_only;
  const std::vector<ValidationProblem> problems = ValidateSplit(split_dir, options);
  for (const ValidationProblem& problem : problems) {
    std::printf("%s: %s\n", problem.where.c_str(), problem.message.c_str());
  }
  if (problems.empty()) {
    std::printf("%s: ok\n", split_dir.c_str());
    return 0;
  }
  std::fprintf(stderr, "error: %s: %zu problem(s)\n", split_dir.c_str(), problems.size());
  return 1;
}

}  // namespace dnd
