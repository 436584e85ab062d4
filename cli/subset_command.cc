#include <cstdio>

#include "cli/commands.h"
#include "ingest/subset/crowd_subset.h"
#include "util/option_parser.h"

namespace dnd {

int RunSubsetCommand(const CommandArgs& args) {
  std::string split, out;
  CrowdSubsetOptions options;
  OptionParser parser(
      "dnd subset --split S --out S2 [--min-crowd 0.12] [--max-crowd X] [--min-people N] "
      "[--max-people N] [--context K]",
      "Make a crowd-density subset that keeps the needed temporal neighbours as context frames "
      "and points into its parent split instead of copying files.");
  parser.AddString("split", &split, "The parent split.", true);
  parser.AddString("out", &out, "The subset split folder to write.", true);
  parser.AddDouble("min-crowd", &options.min_crowd, "Keep frames with crowd density >= this.");
  parser.AddDouble("max-crowd", &options.max_crowd, "Keep frames with crowd density <= this.");
  parser.AddInt("min-people", &options.min_people, "Keep frames with at least N people.");
  parser.AddInt("max-people", &options.max_people, "Keep frames with at most N people.");
  parser.AddInt("context", &options.context, "Neighbour steps kept as context on each side.");
  if (!parser.Parse(args)) return 0;
  Provenance provenance = Provenance::ForCurrentProcess();
  provenance.options = parser.Values();
  const CrowdSubsetSummary summary = MakeCrowdSubset(split, out, options, provenance);
  std::printf(
      "%s: %lld centre frames, %lld context frames (of %lld in %s; %lld without the "
      "needed stats)\n",
      out.c_str(), static_cast<long long>(summary.centre_frames),
      static_cast<long long>(summary.context_frames), static_cast<long long>(summary.parent_frames),
      split.c_str(), static_cast<long long>(summary.missing_stats));
  return 0;
}

}  // namespace dnd
