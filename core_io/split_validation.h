// Checks of a split that every later step relies on (`dnd validate`).
#pragma once

#include <filesystem>
#include <string>
#include <vector>

namespace dnd {

// What `ValidateSplit` checks beyond the always-on checks.
struct ValidationOptions {
  // Every centre frame (train/test) must have a ground-truth file.
  bool require_gt = false;
  // Every centre frame must have a sparse file.
  bool require_sparse = false;
  // Every centre frame must have a mask.
  bool require_mask = false;
  // Every frame must have a pose.
  bool require_pose = false;
  // Read and check every file's pixels (not only its header).
  bool check_pixels = true;

  // Parses a comma list of gt,sparse,mask,pose; throws dnd::Error on unknown names.
  static ValidationOptions FromRequireList(const std::string& list);
};

// One problem found by ValidateSplit.
struct ValidationProblem {
  // Frame id, or "split" for split-level problems.
  std::string where;
  std::string message;
};

// Checks a split folder: unknown schema version, duplicate or unsafe ids, missing or
// unreadable files, sizes that disagree between rgb, sparse, gt, mask and camera,
// NaN/inf/negative depths, non-unit quaternions, neighbours that cannot be found, context
// frames without context_of, and frame_count. Never throws for a bad split: a split that
// cannot even be read gives one problem.
std::vector<ValidationProblem> ValidateSplit(const std::filesystem::path& dir,
                                             const ValidationOptions& options);

}  // namespace dnd
