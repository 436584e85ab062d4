#include <cstdio>

#include "cli/commands.h"
#include "ingest/tum/tum_ingest.h"
#include "util/error.h"
#include "util/option_parser.h"
#include "util/string_util.h"

namespace dnd {

namespace {

int64_t SecondsOption(const std::string& text, const char* name, bool allow_negative) {
  const std::optional<int64_t> ns = ParseDecimalToNanoseconds(text, 1'000'000'000);
  Check(ns.has_value(), "ingest tum: --", name, " must be decimal seconds, got '", text, "'");
  Check(allow_negative || *ns > 0, "ingest tum: --", name, " must be > 0, got '", text, "'");
  return *ns;
}

}  // namespace

int RunIngestTumCommand(const CommandArgs& args) {
  TumIngestOptions options;
  std::string input, out, camera, masks, list;
  std::string max_difference = "0.02", offset = "0", max_pose_gap = "0.1", max_neighbor_dt = "0.1";
  OptionParser parser(
      "dnd ingest tum --input SEQUENCE_DIR --out SPLIT [--camera FILE] [--masks DIR]",
      "Ingest a TUM RGB-D sequence: Kinect depth as ground truth, its values at "
      "<= 200 SIFT keypoints as sparse input, mocap poses.");
  parser.AddString("input", &input, "Sequence folder (rgb.txt, depth.txt, groundtruth.txt).", true);
  parser.AddString("out", &out, "Output split folder.", true);
  parser.AddString(
      "camera", &camera,
      "Camera file (calibration.json) instead of the published fr1/fr2/fr3 calibration.");
  parser.AddString("masks", &masks,
                   "Folder of 16-bit instance PNGs named after the rgb.txt paths, or a COCO "
                   "instance JSON file (Detectron2 / MMDetection; persons by category name).");
  parser.AddString(
      "mask-source", &options.mask_source,
      "What made the masks, recorded as split.json's mask_source, e.g. oracle for a synthetic "
      "capture's exact masks (default: coco_json for a .json file, else external).");
  parser.AddString("partition-list", &list,
                   "Partition list file (default: the repository's list).");
  parser.AddChoice("partition", &options.partition, {"train", "test"},
                   "The partition of all frames (overrides the list).");
  parser.AddString("sequence", &options.sequence, "Sequence name (default: the folder name).");
  parser.AddString("max-difference", &max_difference,
                   "Largest rgb-depth time difference, seconds.");
  parser.AddString("offset", &offset, "Time offset added to depth timestamps, seconds.");
  parser.AddString("max-pose-gap", &max_pose_gap,
                   "Largest gap between groundtruth rows to interpolate across, seconds.");
  parser.AddString("max-neighbor-dt", &max_neighbor_dt,
                   "Largest time between temporal neighbours, seconds.");
  parser.AddInt("step", &options.frame_step, "Keep every k-th associated frame.");
  parser.AddInt("limit-frames", &options.max_frames, "Stop after this many frames (0 = all).");
  parser.AddAlias("max-frames", "limit-frames");
  parser.AddInt("max-keypoints", &options.sift.max_keypoints,
                "SIFT keypoints per frame (sparse input).");
  parser.AddDouble("search-radius", &options.sift.search_radius_px,
                   "Largest distance (px) from a keypoint to the valid depth pixel it takes.");
  parser.AddFlag("sparse-drop-on-person", &options.sift.drop_on_person,
                 "Drop sparse samples on person pixels (needs --masks).");
  parser.AddFlag("overwrite", &options.overwrite, "Replace an existing split in --out.");
  if (!parser.Parse(args)) return 0;
  options.input_dir = input;
  options.out_dir = out;
  options.camera_file = camera;
  options.masks_dir = masks;
  options.partition_list = list;
  options.max_difference_ns = SecondsOption(max_difference, "max-difference", false);
  options.offset_ns = SecondsOption(offset, "offset", true);
  options.max_pose_gap_ns = SecondsOption(max_pose_gap, "max-pose-gap", false);
  options.max_neighbor_dt_ns = SecondsOption(max_neighbor_dt, "max-neighbor-dt", false);
  const TumIngestSummary s = IngestTum(options);
  std::printf(
      "%s: %lld frames written (%s, camera %s) of %lld rgb / %lld depth / %lld pose entries; "
      "skipped: %lld without depth match, %lld missing rgb, %lld missing depth, %lld without "
      "pose, %lld by --step; %lld duplicate groundtruth rows dropped; %lld without mask; %lld "
      "sparse points (%.1f per frame), %lld "
      "keypoints without depth\n",
      out.c_str(), static_cast<long long>(s.frames_written), s.partition.c_str(),
      s.camera_source.c_str(), static_cast<long long>(s.rgb_entries),
      static_cast<long long>(s.depth_entries), static_cast<long long>(s.pose_entries),
      static_cast<long long>(s.skipped_no_depth_match),
      static_cast<long long>(s.skipped_missing_rgb),
      static_cast<long long>(s.skipped_missing_depth), static_cast<long long>(s.skipped_no_pose),
      static_cast<long long>(s.skipped_by_step), static_cast<long long>(s.pose_duplicates),
      static_cast<long long>(s.frames_without_mask), static_cast<long long>(s.sparse_points),
      s.frames_written > 0 ? static_cast<double>(s.sparse_points) / s.frames_written : 0.0,
      static_cast<long long>(s.keypoints_without_depth));
  return 0;
}

}  // namespace dnd
