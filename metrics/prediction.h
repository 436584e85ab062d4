// Prediction folders and stacks that `dnd eval` reads, and their `pred.json`.
//
// A prediction is either
//   a folder of depth files named by frame id (<id>.tiff, .exr, .png, .npy or .depth, any
//   format core_io reads) with a `pred.json`, or
//   one .npy of shape (N, H, W) with its metadata in `<stem>.json` beside it (or, if that does
//   not exist, `pred.json` in the same folder); `frame_ids` gives the id of each slice, or
//   a folder whose `pred.json` names such a stack in `file` (what `dnd predict --out` writes);
//   the folder then evaluates as that stack, and other depth files in it are ignored.
// Predictions are always matched to frames by id, never by file order.
//
// pred.json fields:
//   kind          metric_depth | relative_depth | relative_inverse_depth (required)
//   format        auto (by extension, the default) | tiff | exr | png16 | npy | kapture_depth
//   scale         stored value per metre for png16 and uint16 .npy (e.g. 1000); for relative
//                 kinds any positive number (alignment removes it)
//   method        name of the method (optional; `dnd eval --name` overrides it)
//   frame_ids     for a stack: the frame id of each of the N slices, in order (required there)
//   split_hash    for a stack: SplitHash() of the split it was made for (informative: a subset
//                 of that split can be evaluated; ids decide)
//   file          for a folder: the (N, H, W) .npy stack inside it that holds the predictions,
//                 relative to the folder ("depth.npy"); for a stack: its own file name
#pragma once

#include <nlohmann/json.hpp>

#include <filesystem>
#include <functional>
#include <map>
#include <string>
#include <vector>

#include "core/image.h"

namespace dnd {

// What a method's values mean.
enum class PredictionKind { kMetricDepth, kRelativeDepth, kRelativeInverseDepth };

// Returns "metric_depth", "relative_depth" or "relative_inverse_depth".
std::string PredictionKindName(PredictionKind kind);
// Parses a kind name; throws dnd::Error naming `source` for unknown names.
PredictionKind PredictionKindFromName(const std::string& name, const std::string& source);

// The contents of pred.json.
struct PredictionInfo {
  PredictionKind kind = PredictionKind::kMetricDepth;
  std::string format = "auto";
  double scale = 0.0;
  std::string method;
  std::vector<std::string> frame_ids;
  std::string split_hash;
  std::string file;
};

// Converts pred.json contents to and from JSON (FromJson throws dnd::Error naming `source`).
nlohmann::json PredictionInfoToJson(const PredictionInfo& info);
PredictionInfo PredictionInfoFromJson(const nlohmann::json& json, const std::string& source);

// Writes `dir/pred.json` atomically.
void WritePredictionInfo(const std::filesystem::path& dir, const PredictionInfo& info);

// File name of the metadata inside a prediction folder.
inline constexpr const char* kPredictionInfoFileName = "pred.json";

// An opened prediction folder or stack: which ids it has, and their raw values on demand.
class PredictionSource {
 public:
  // Opens a folder (with `file`: the stack it names) or an (N, H, W) .npy; throws dnd::Error
  // naming the path when pred.json is missing or malformed, `file` names no .npy in the folder,
  // or a stack's frame_ids disagree with its shape or repeat an id.
  static PredictionSource Open(const std::filesystem::path& path);
  // Wraps in-memory predictions (frame id -> raw values, as stored; e.g. from Python) described
  // by `info` (its frame_ids become the map's ids, `file` is ignored); path() is empty.
  static PredictionSource FromMemory(PredictionInfo info, std::map<std::string, DepthMap> depths);
  // Wraps predictions held elsewhere (e.g. NumPy arrays the caller keeps alive while the source
  // is used), without copying them up front: `load(id)` returns the values of one of `ids` and
  // must be thread-safe. Otherwise as FromMemory.
  static PredictionSource FromLoader(PredictionInfo info, const std::vector<std::string>& ids,
                                     std::function<DepthMap(const std::string& id)> load);

  // Returns the metadata.
  const PredictionInfo& info() const { return info_; }
  // Returns the path it was opened from.
  const std::filesystem::path& path() const { return path_; }
  // Returns true when a prediction for `id` exists.
  bool Has(const std::string& id) const;
  // Reads the raw prediction of `id` (values as stored, / scale for integer formats);
  // `width`/`height` are needed for kapture_depth. Thread-safe. Throws dnd::Error naming the
  // file when it cannot be read or two files claim the id.
  DepthMap Load(const std::string& id, int width, int height) const;
  // Load() into `*depth`, reusing the buffer it holds where the format allows (float32 TIFF,
  // stacks), so that a loop over images of one size allocates nothing.
  void LoadInto(const std::string& id, int width, int height, DepthMap* depth) const;
  // Returns every id it holds, sorted.
  std::vector<std::string> Ids() const;

 private:
  // Reads the stack at `stack_path` described by `info` (read from `info_path`).
  static PredictionSource OpenStack(const std::filesystem::path& stack_path, PredictionInfo info,
                                    const std::filesystem::path& info_path);

  std::filesystem::path path_;
  PredictionInfo info_;
  bool is_stack_ = false;
  std::map<std::string, std::vector<std::filesystem::path>> files_;  // folder: id -> files
  std::map<std::string, size_t> stack_index_;                        // stack: id -> slice
  std::vector<DepthMap> stack_;
  std::function<DepthMap(const std::string&)> load_;  // FromLoader: ids in stack_index_
};

}  // namespace dnd
