#include <cstdio>

#include "cli/commands.h"
#include "ingest/pack/pack_writer.h"
#include "util/error.h"
#include "util/option_parser.h"
#include "util/progress.h"
#include "util/string_util.h"

namespace dnd {

int RunPackCommand(const CommandArgs& args) {
  PackOptions o;
  std::string size = "256x192";
  bool no_flow = false;
  bool quiet = false;
  OptionParser parser(
      "dnd pack --split SPLIT --size WxH [--sparse-variant NAME] [--limit-frames N] [--partition "
      "train|test] [--flow-dir DIR] --out PACK",
      "Resize a split once into a training pack (train centres, train-derived neighbours, poses, "
      "DIS optical flow, or flow imported from .flo files) or a test pack for `dnd predict`; never "
      "reads ground truth.");
  parser.AddString("split", &o.split_dir, "The split folder.", true);
  parser.AddString("out", &o.out_dir, "The pack folder to write.", true);
  parser.AddString("size", &size, "Pack resolution WxH, multiples of 32 (256x192, 384x288).");
  parser.AddString("sparse-variant", &o.sparse_variant,
                   "Sparse variant name (empty: the sparse files).");
  parser.AddAlias("sparse", "sparse-variant");
  parser.AddInt("limit-frames", &o.max_frames, "Keep at most N centre frames, evenly spaced.");
  parser.AddAlias("max-frames", "limit-frames");
  parser.AddChoice("partition", &o.partition, {"train", "test"}, "The frames to pack.");
  parser.AddFlag("skip-without-sparse", &o.skip_without_sparse,
                 "Leave out the frames without sparse input (e.g. queries that failed to localize: "
                 "no prediction, counted as missing by dnd eval --allow-missing).");
  parser.AddInt("frames-per-shard", &o.frames_per_shard, "Frames per .npy shard.");
  parser.AddFlag("no-flow", &no_flow, "Write zero flow instead of computing DIS flow.");
  parser.AddString(
      "flow-dir", &o.flow_dir,
      "Import the flow of another method instead of DIS: Middlebury .flo files "
      "DIR/<centre id>_to_<neighbour id>.flo (ids as in frames.jsonl), the flow from the centre "
      "frame t to its neighbour t' (I_t(p) ~ I_t'(p + flow)) in pixels at the file's own "
      "resolution, resized to --size with u scaled by W_pack / W_flo and v by H_pack / H_flo; "
      "one file for every centre and neighbour the pack uses, a missing one is an error. "
      "Manifest flow_method: flo_import.");
  parser.AddFlag("quiet", &quiet, "No progress display.");
  if (!parser.Parse(args)) return 0;
  if (quiet) Progress::SetQuiet(true);
  const size_t x = size.find('x');
  const auto w = x == std::string::npos ? std::nullopt : ParseInt64(size.substr(0, x));
  const auto h = x == std::string::npos ? std::nullopt : ParseInt64(size.substr(x + 1));
  Check(w && h, "--size must be WxH (e.g. 256x192), got '", size, "'");
  o.width = static_cast<int>(*w);
  o.height = static_cast<int>(*h);
  o.flow = !no_flow;
  const PackSummary s = WritePack(o);
  if (!o.flow_dir.empty()) {
    std::printf("imported %lld .flo files from %s (%lld unknown vectors set to 0)\n",
                static_cast<long long>(s.flo_files), o.flow_dir.c_str(),
                static_cast<long long>(s.flo_unknown_vectors));
  }
  std::printf(
      "packed %s: %lld centres, %lld context frames, %lld neighbours (refused test-derived %lld, "
      "without pose %lld), %lld sparse points (%lld merged), frames without sparse %lld, "
      "without mask %lld, left out without sparse %lld -> %s\n",
      o.partition.c_str(), static_cast<long long>(s.centres),
      static_cast<long long>(s.context_frames), static_cast<long long>(s.neighbours_used),
      static_cast<long long>(s.neighbours_refused_test),
      static_cast<long long>(s.neighbours_without_pose), static_cast<long long>(s.sparse_points),
      static_cast<long long>(s.sparse_points_merged),
      static_cast<long long>(s.frames_without_sparse),
      static_cast<long long>(s.frames_without_mask),
      static_cast<long long>(s.centres_skipped_without_sparse), o.out_dir.c_str());
  std::printf(
      "depth range: split gt_valid_range_m [%g, %g]; sparse depths p1 %.3g, p50 %.3g, p99 %.3g, "
      "max %.3g m (%lld points)\n",
      s.depth_valid_range_m[0], s.depth_valid_range_m[1], s.sparse_depth_m.p1, s.sparse_depth_m.p50,
      s.sparse_depth_m.p99, s.sparse_depth_m.p100, static_cast<long long>(s.sparse_depth_m.count));
  return 0;
}

}  // namespace dnd
