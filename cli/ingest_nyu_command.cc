#include <cstdio>
#include <filesystem>

#include "cli/commands.h"
#include "ingest/nyu/nyu_ingest.h"
#include "util/error.h"
#include "util/option_parser.h"
#include "util/string_util.h"

namespace dnd {

int RunIngestNyuCommand(const CommandArgs& args) {
  std::string input, out, splits, gt = "filled", partition = "train";
  std::string max_sync = "0.05", max_neighbor_dt = "1.0";
  bool labeled = false, raw = false, overwrite = false, drop_on_person = false;
  int64_t max_frames = 0, step = 10;
  int max_keypoints = 200, min_inliers = 30;
  double search_radius = 2.0, reprojection = 2.0;
  OptionParser parser(
      "dnd ingest nyu --input PATH --out SPLIT [--labeled | --raw]",
      "Ingest NYU Depth v2: the labelled .mat (with splits.mat) or raw dump "
      "folders; Kinect depth as ground truth, <= 200 SIFT samples as sparse input.");
  parser.AddString("input", &input, "nyu_depth_v2_labeled.mat, or a raw dump (scene) folder.",
                   true);
  parser.AddString("out", &out, "Output split folder.", true);
  parser.AddFlag("labeled", &labeled, "Input is the labelled .mat (assumed for a file).");
  parser.AddFlag("raw", &raw, "Input is a raw dump folder (assumed for a folder).");
  parser.AddString("splits", &splits, "splits.mat (labelled; empty: the one beside the .mat).");
  parser.AddChoice("gt", &gt, {"filled", "raw"},
                   "Labelled ground truth: filled (depths) or raw (rawDepths).");
  parser.AddChoice("partition", &partition, {"train", "test"}, "Raw: partition of every frame.");
  parser.AddInt("step", &step, "Raw: keep every k-th synchronised frame (paper: 10).");
  parser.AddString("max-sync-difference", &max_sync,
                   "Raw: largest colour-depth time difference, seconds.");
  parser.AddString("max-neighbor-dt", &max_neighbor_dt,
                   "Raw: largest time between temporal neighbours, seconds.");
  parser.AddInt("min-inliers", &min_inliers, "Raw: PnP inliers below this break the chain.");
  parser.AddDouble("reprojection-error", &reprojection, "Raw: PnP RANSAC threshold, pixels.");
  parser.AddInt("limit-frames", &max_frames, "Stop after this many frames (0 = all).");
  parser.AddAlias("max-frames", "limit-frames");
  parser.AddInt("max-keypoints", &max_keypoints, "SIFT keypoints per frame (sparse input).");
  parser.AddDouble("search-radius", &search_radius,
                   "Largest distance (px) from a keypoint to the valid depth pixel it takes.");
  parser.AddFlag("sparse-drop-on-person", &drop_on_person,
                 "Labelled: drop sparse samples on person pixels.");
  parser.AddFlag("overwrite", &overwrite, "Replace an existing split in --out.");
  if (!parser.Parse(args)) return 0;
  Check(!(labeled && raw), "ingest nyu: pass --labeled or --raw, not both");
  if (!labeled && !raw) {
    labeled = std::filesystem::is_regular_file(input);
    raw = !labeled;
  }
  SiftSparsifyOptions sift;
  sift.max_keypoints = max_keypoints;
  sift.search_radius_px = search_radius;
  sift.drop_on_person = drop_on_person;
  if (labeled) {
    NyuLabeledIngestOptions options;
    options.mat_file = input;
    options.splits_file = splits;
    options.out_dir = out;
    options.gt = gt;
    options.max_frames = max_frames;
    options.overwrite = overwrite;
    options.sift = sift;
    const NyuLabeledIngestSummary s = IngestNyuLabeled(options);
    std::printf(
        "%s: %lld labelled frames written of %lld (train %lld, test %lld, %lld in neither list); "
        "person label %d, %lld frames with people; %lld sparse points (%.1f per frame)\n",
        out.c_str(), static_cast<long long>(s.frames_written),
        static_cast<long long>(s.frames_in_file), static_cast<long long>(s.train),
        static_cast<long long>(s.test), static_cast<long long>(s.unlisted), s.person_label,
        static_cast<long long>(s.frames_with_people), static_cast<long long>(s.sparse_points),
        s.frames_written > 0 ? static_cast<double>(s.sparse_points) / s.frames_written : 0.0);
    return 0;
  }
  NyuRawIngestOptions options;
  options.input_dir = input;
  options.out_dir = out;
  options.step = step;
  options.partition = partition;
  options.max_frames = max_frames;
  options.overwrite = overwrite;
  options.sift = sift;
  options.pnp.min_inliers = min_inliers;
  options.pnp.reprojection_error_px = reprojection;
  const std::optional<int64_t> sync_ns = ParseDecimalToNanoseconds(max_sync, 1'000'000'000);
  Check(sync_ns && *sync_ns > 0, "ingest nyu: --max-sync-difference must be seconds > 0");
  options.max_sync_difference_ns = *sync_ns;
  const std::optional<int64_t> dt_ns = ParseDecimalToNanoseconds(max_neighbor_dt, 1'000'000'000);
  Check(dt_ns && *dt_ns > 0, "ingest nyu: --max-neighbor-dt must be seconds > 0");
  options.max_neighbor_dt_ns = *dt_ns;
  const NyuRawIngestSummary s = IngestNyuRaw(options);
  std::printf(
      "%s: %lld scenes, %lld depth / %lld colour dumps, %lld synchronised (%lld skipped), every "
      "%lldth kept: %lld frames, %lld written (%lld unreadable); PnP chain: %lld ok, %lld failed, "
      "%lld sequences, inliers min %lld mean %.1f; %lld sparse points (%.1f per frame)\n",
      out.c_str(), static_cast<long long>(s.scenes), static_cast<long long>(s.depth_files),
      static_cast<long long>(s.rgb_files), static_cast<long long>(s.synced),
      static_cast<long long>(s.skipped_sync), static_cast<long long>(step),
      static_cast<long long>(s.kept_after_step), static_cast<long long>(s.frames_written),
      static_cast<long long>(s.skipped_unreadable), static_cast<long long>(s.pnp_ok),
      static_cast<long long>(s.pnp_failed), static_cast<long long>(s.sequences),
      static_cast<long long>(s.inliers_min), s.inliers_mean,
      static_cast<long long>(s.sparse_points),
      s.frames_written > 0 ? static_cast<double>(s.sparse_points) / s.frames_written : 0.0);
  return 0;
}

}  // namespace dnd
