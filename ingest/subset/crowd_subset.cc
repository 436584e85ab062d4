#include "ingest/subset/crowd_subset.h"

#include <nlohmann/json.hpp>

#include <set>

#include "core/split.h"
#include "util/error.h"
#include "util/file_util.h"

namespace dnd {

namespace fs = std::filesystem;
using nlohmann::json;

void CrowdSubsetOptions::Check() const {
  dnd::Check(min_crowd >= 0 || max_crowd >= 0 || min_people >= 0 || max_people >= 0,
             "subset: give at least one of --min-crowd, --max-crowd, --min-people, --max-people");
  dnd::Check(min_crowd <= 1 && max_crowd <= 1, "subset: crowd density bounds must be <= 1");
  dnd::Check(max_crowd < 0 || min_crowd < 0 || min_crowd <= max_crowd,
             "subset: --min-crowd must not exceed --max-crowd");
  dnd::Check(max_people < 0 || min_people < 0 || min_people <= max_people,
             "subset: --min-people must not exceed --max-people");
  dnd::Check(context >= 0 && context <= 16, "subset: --context must be in [0, 16]");
}

namespace {

std::string Rebase(const std::string& path, const fs::path& prefix) {
  if (path.empty()) return path;
  if (fs::path(path).is_absolute()) return path;
  return (prefix / path).lexically_normal().string();
}

}  // namespace

CrowdSubsetSummary MakeCrowdSubset(const fs::path& parent_dir, const fs::path& out,
                                   const CrowdSubsetOptions& options, Provenance provenance) {
  options.Check();
  const fs::path parent_abs = fs::weakly_canonical(fs::absolute(parent_dir));
  const fs::path out_abs = fs::weakly_canonical(fs::absolute(out));
  Check(parent_abs != out_abs, "subset: --out must differ from the parent split");
  const Split parent = ReadSplit(parent_dir);
  CrowdSubsetSummary summary;
  summary.parent_frames = static_cast<int64_t>(parent.frames.size());

  std::vector<bool> centre(parent.frames.size(), false);
  for (size_t i = 0; i < parent.frames.size(); ++i) {
    const FrameRecord& frame = parent.frames[i];
    if (frame.partition == Partition::kContext) continue;
    const FrameStats& s = frame.stats;
    const bool need_crowd = options.min_crowd >= 0 || options.max_crowd >= 0;
    const bool need_people = options.min_people >= 0 || options.max_people >= 0;
    if ((need_crowd && s.crowd_density < 0) || (need_people && s.num_people < 0)) {
      ++summary.missing_stats;
      continue;
    }
    bool keep = true;
    if (options.min_crowd >= 0 && s.crowd_density < options.min_crowd) keep = false;
    if (options.max_crowd >= 0 && s.crowd_density > options.max_crowd) keep = false;
    if (options.min_people >= 0 && s.num_people < options.min_people) keep = false;
    if (options.max_people >= 0 && s.num_people > options.max_people) keep = false;
    centre[i] = keep;
  }
  // Context: walk `context` steps to each side from every centre frame.
  std::vector<int> context_of(parent.frames.size(), -1);  // partition index of the centre
  for (size_t i = 0; i < parent.frames.size(); ++i) {
    if (!centre[i]) continue;
    for (int side = 0; side < 2; ++side) {
      int64_t current = static_cast<int64_t>(i);
      for (int step = 0; step < options.context; ++step) {
        current = parent.Neighbors(static_cast<size_t>(current))[side];
        if (current < 0) break;
        if (!centre[current] && context_of[current] < 0) {
          context_of[current] = static_cast<int>(parent.frames[i].partition);
        }
      }
    }
  }
  std::error_code error;
  const fs::path prefix = fs::relative(parent_abs, out_abs, error);
  Check(!error, "subset: cannot express ", parent_abs.string(), " relative to ", out_abs.string());
  std::set<std::string> kept_ids;
  for (size_t i = 0; i < parent.frames.size(); ++i) {
    if (centre[i] || context_of[i] >= 0) kept_ids.insert(parent.frames[i].id);
  }
  std::vector<FrameRecord> frames;
  for (size_t i = 0; i < parent.frames.size(); ++i) {
    if (!centre[i] && context_of[i] < 0) continue;
    FrameRecord frame = parent.frames[i];
    if (centre[i]) {
      ++summary.centre_frames;
    } else {
      ++summary.context_frames;
      frame.context_of = static_cast<Partition>(context_of[i]);
      frame.partition = Partition::kContext;
    }
    frame.rgb = Rebase(frame.rgb, prefix);
    frame.sparse = Rebase(frame.sparse, prefix);
    frame.gt = Rebase(frame.gt, prefix);
    frame.gt_confidence = Rebase(frame.gt_confidence, prefix);
    frame.gt_reason = Rebase(frame.gt_reason, prefix);
    frame.mask = Rebase(frame.mask, prefix);
    for (auto& [name, path] : frame.sparse_variants) path = Rebase(path, prefix);
    std::vector<std::string> neighbors;
    for (const std::string& id : frame.neighbors) {
      if (kept_ids.count(id) != 0) neighbors.push_back(id);
    }
    frame.neighbors = neighbors;
    frames.push_back(std::move(frame));
  }
  SplitInfo info = parent.info;
  for (auto& [name, variant] : info.sparse_variants)
    variant.path_pattern = Rebase(variant.path_pattern, prefix);
  if (info.model && !fs::path(info.model->path).is_absolute()) {
    info.model->path = Rebase(info.model->path, prefix);
  }
  info.extra["parent_split"] = {{"path", prefix.string()},
                                {"frames_sha256", SplitHash(parent_dir)}};
  json criteria = json::object();
  if (options.min_crowd >= 0) criteria["min_crowd"] = options.min_crowd;
  if (options.max_crowd >= 0) criteria["max_crowd"] = options.max_crowd;
  if (options.min_people >= 0) criteria["min_people"] = options.min_people;
  if (options.max_people >= 0) criteria["max_people"] = options.max_people;
  criteria["context"] = options.context;
  criteria["centre_frames"] = summary.centre_frames;
  criteria["context_frames"] = summary.context_frames;
  info.extra["subset"] = criteria;
  provenance.AddInputHash("parent_split", parent_abs.string(), SplitHash(parent_dir));
  info.provenance = json::parse(provenance.ToJson());
  CreateDirectories(out);
  provenance.WriteToDirectory(out);
  WriteSplit(out, info, frames);
  return summary;
}

}  // namespace dnd
