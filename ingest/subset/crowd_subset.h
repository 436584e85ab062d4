// Crowd-density subsets of a split (`dnd subset`) that point into their parent instead of
// copying files.
//
// A centre frame (train or test) is kept when its stats satisfy every given bound
// (crowd_density >= min_crowd, <= max_crowd, num_people >= min_people, <= max_people); frames
// without the needed stat are not kept. The temporal neighbours of every kept centre frame
// (Split::Neighbors, `context` steps to each side) are added as `context` frames with
// `context_of` = the centre's partition, unless they are centre frames themselves. Every path of
// the subset is rewritten relative to the subset folder ("../parent/rgb/x.png"); split.json
// gains "parent_split" {path, frames_sha256} and "subset" {the criteria}.
#pragma once

#include <cstdint>
#include <filesystem>

#include "util/provenance.h"

namespace dnd {

// Selection criteria of MakeCrowdSubset(); negative = no bound.
struct CrowdSubsetOptions {
  double min_crowd = -1;
  double max_crowd = -1;
  int64_t min_people = -1;
  int64_t max_people = -1;
  // Neighbour steps on each side kept as context.
  int context = 1;

  // Throws dnd::Error when no bound is given or a bound is out of range.
  void Check() const;
};

// What MakeCrowdSubset() did.
struct CrowdSubsetSummary {
  int64_t parent_frames = 0;
  int64_t centre_frames = 0;
  int64_t context_frames = 0;
  int64_t missing_stats = 0;
};

// Writes the subset of `parent` into `out` (split.json, frames.jsonl, provenance.json).
// Throws dnd::Error when the parent cannot be read or `out` is the parent.
CrowdSubsetSummary MakeCrowdSubset(const std::filesystem::path& parent,
                                   const std::filesystem::path& out,
                                   const CrowdSubsetOptions& options, Provenance provenance);

}  // namespace dnd
