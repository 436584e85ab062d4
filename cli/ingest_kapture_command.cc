#include <cstdio>

#include <nlohmann/json.hpp>

#include "cli/commands.h"
#include "ingest/kapture/kapture_ingest.h"
#include "ingest/kapture/kapture_time_share.h"
#include "util/error.h"
#include "util/file_util.h"
#include "util/option_parser.h"
#include "util/progress.h"
#include "util/string_util.h"

namespace dnd {

namespace {

// The flags of `dnd ingest kapture` as text and numbers; Check() turns them into options.
struct IngestKaptureFlags {
  std::string input, out, masks, dataset, sensors, timestamp_unit = "us", world_up;
  std::string gt_source = "auto", lidar_sensors, mask_kind = "auto", mask_source;
  std::string sparse = "colmap", sparse_points = "track", scale = "metric", colmap_model;
  std::string map_images = "all", matcher, colmap_binary = "colmap", test_list, test_sequences;
  std::string test_time_range, stage = "all", shard, gt_occlusion = "surface";
  std::string gt_person = "cluster+fill", depth_time = "interpolate";
  double gt_skirt = 0.5, depth_time_margin = 0.05, gt_edge_jump = 0.1;
  double gt_person_max_width_m = 1.0, gt_person_max_height_m = 2.2;
  int gt_edge_points = 2, gt_edge_radius_px = 1;
  double gt_edge_angle_deg = 10.0, gt_near_window_s = 0.1, depth_window_s = 0.1;
  double lidar_window_s = 0.3, max_pose_gap_s = 0.25, occlusion_tolerance = -1;
  double occlusion_radius_px = 8.0, zbuffer_radius_px = 2.0, min_depth_m = 0.1, max_depth_m = 100.0,
         splat_radius_px = 2.0;
  int max_width = 0, max_features = 2048, sequential_overlap = 5, threads = 2;
  int colmap_max_image_size = 0, min_track_length = 3, sift_first_octave = 0;
  double min_tri_angle_deg = 2.0;
  double test_last_share = 0.0;
  int test_every = 0;
  std::string world_up_from;
  int64_t max_frames = 0;
  bool quiet = false, colmap_verbose = false, keep_dynamic_points = false;

  KaptureIngestOptions Check() const {
    KaptureIngestOptions o;
    o.input = input;
    o.out = out;
    o.masks = masks;
    o.dataset = dataset;
    if (!sensors.empty()) o.sensors = SplitAndTrim(sensors, ',');
    o.timestamp_unit = TimestampUnitFromName(timestamp_unit);
    std::string up_text = world_up;
    if (!world_up_from.empty()) {
      dnd::Check(world_up.empty(), "give --world-up or --world-up-from, not both");
      const nlohmann::json scene = nlohmann::json::parse(ReadFileToString(world_up_from));
      const auto it = scene.find("world_up");
      dnd::Check(it != scene.end() && it->is_array() && it->size() == 3 && (*it)[0].is_number() &&
                     (*it)[1].is_number() && (*it)[2].is_number(),
                 world_up_from, ": no world_up [x, y, z]");
      up_text =
          StrCat((*it)[0].get<double>(), ",", (*it)[1].get<double>(), ",", (*it)[2].get<double>());
    }
    if (!up_text.empty()) {
      const std::vector<std::string> parts = SplitAndTrim(up_text, ',');
      dnd::Check(parts.size() == 3, "--world-up must be X,Y,Z, got '", up_text, "'");
      Eigen::Vector3d up;
      for (int i = 0; i < 3; ++i) {
        const std::optional<double> v = ParseDouble(parts[i]);
        dnd::Check(v.has_value(), "--world-up: '", parts[i], "' is not a number");
        up[i] = *v;
      }
      dnd::Check(up.norm() > 0, "--world-up must not be zero");
      o.world_up = up.normalized();
    }
    o.max_pose_gap_s = max_pose_gap_s;
    o.gt_source = gt_source;
    o.gt.window_s = lidar_window_s;
    o.gt.depth_window_s = depth_window_s;
    o.gt.depth_time = DepthTimeModeFromName(depth_time);
    o.gt.projection.time_blend_margin = depth_time_margin;
    if (!lidar_sensors.empty()) o.gt.sensors = SplitAndTrim(lidar_sensors, ',');
    o.gt.projection.occlusion = gt_occlusion;
    dnd::Check(gt_person == "cluster+fill" || gt_person == "cluster" || gt_person == "none",
               "--gt-person must be cluster+fill, cluster or none, not '", gt_person, "'");
    o.gt.projection.person.enabled = gt_person != "none";
    o.gt.projection.person.fill = gt_person == "cluster+fill";
    o.gt.projection.person.max_width_m = gt_person_max_width_m;
    o.gt.projection.person.max_height_m = gt_person_max_height_m;
    o.gt.mesh.min_edge_angle_deg = gt_edge_angle_deg;
    o.gt.projection.near_window_s = gt_near_window_s;
    o.gt.projection.skirt_fraction = gt_skirt;
    o.gt.projection.edge_min_points = gt_edge_points;
    o.gt.projection.edge_radius_px = gt_edge_radius_px;
    o.gt.projection.edge_jump = gt_edge_jump;
    o.gt.projection.occlusion_tolerance = occlusion_tolerance;
    o.gt.projection.zbuffer_radius_px = zbuffer_radius_px;
    o.gt.projection.occlusion_radius_px = occlusion_radius_px;
    o.gt.projection.min_depth_m = min_depth_m;
    o.gt.projection.max_depth_m = max_depth_m;
    o.mask_mode = MaskModeFromName(mask_kind);
    o.mask_source = mask_source;
    o.max_width = max_width;
    o.sparse = sparse;
    o.sparse_points = sparse_points;
    o.sparse_splat_radius_px = splat_radius_px;
    o.drop_dynamic_points = !keep_dynamic_points;
    o.min_track_length = min_track_length;
    o.min_triangulation_angle_deg = min_tri_angle_deg;
    o.scale = scale;
    o.colmap_model = colmap_model;
    o.map_images = map_images;
    o.matcher = matcher;
    o.colmap.binary = colmap_binary;
    o.colmap.max_num_features = max_features;
    o.colmap.max_image_size = colmap_max_image_size;
    o.colmap.first_octave = sift_first_octave;
    o.colmap.sequential_overlap = sequential_overlap;
    o.colmap.verbose = colmap_verbose;
    o.test_list = test_list;
    if (!test_sequences.empty()) o.test_sequences = SplitAndTrim(test_sequences, ',');
    if (!test_time_range.empty()) {
      const std::vector<std::string> parts = SplitAndTrim(test_time_range, ',');
      dnd::Check(parts.size() == 2 && ParseInt64(parts[0]) && ParseInt64(parts[1]),
                 "--test-time-range must be START,END (raw kapture timestamps)");
      o.test_time_range = std::make_pair(*ParseInt64(parts[0]), *ParseInt64(parts[1]));
    }
    if (test_last_share != 0.0) {
      dnd::Check(test_time_range.empty(), "give --test-last-share or --test-time-range, not both");
      dnd::Check(test_last_share > 0.0 && test_last_share < 1.0,
                 "--test-last-share must be in (0, 1)");
      o.test_time_range = LastShareOfImageTimes(input, test_last_share);
    }
    o.test_every = test_every;
    o.num_threads = threads;
    o.max_frames_per_sensor = max_frames;
    o.stage = stage;
    o.shard = shard;
    o.Check();
    return o;
  }
};

}  // namespace

int RunIngestKaptureCommand(const CommandArgs& args) {
  IngestKaptureFlags f;
  OptionParser parser(
      "dnd ingest kapture --input DIR --out SPLIT [--masks DIR] [--sensors ID,...] "
      "[--timestamp-unit us|ns|s|seq] [--world-up X,Y,Z] [--stage all|model|frames|merge "
      "[--shard I/N]] ...",
      "Turn a kapture capture into a split: undistorted PINHOLE images, person masks, LiDAR "
      "ground truth (de-skewed, z-buffered, with confidence) and sparse depth from a metric "
      "COLMAP model built with the known poses.\n"
      "Sharded (job arrays, e.g. Slurm): run `--stage model` once (selects the frames, writes "
      "the images COLMAP needs, builds or reuses the model, writes SPLIT/shards/plan.json), then "
      "`--stage frames --shard I/N` for I = 0..N-1 (e.g. --shard $SLURM_ARRAY_TASK_ID/N; shard I "
      "takes the I-th contiguous block of the full time-ordered frame list; a rerun skips the "
      "frames whose done marker SPLIT/shards/frames/<id>.json and files are complete), then "
      "`--stage merge` once (fails naming missing shards; writes split.json last). Every stage "
      "needs the same other options.");
  parser.AddString("input", &f.input, "The kapture folder (holds sensors/).", true);
  parser.AddString("out", &f.out, "The split folder to write.", true);
  parser.AddString("masks", &f.masks,
                   "Person masks: <DIR>/<image path relative to records_data>.png, 16-bit, "
                   "0 = background, k = instance (binary masks are split into components); or "
                   "FILE.json, COCO instance JSON (Detectron2 / MMDetection; persons by category "
                   "name, images matched by path or file name).");
  parser.AddChoice("mask-kind", &f.mask_kind, {"auto", "instance", "binary"}, "Mask kind.");
  parser.AddString("mask-source", &f.mask_source,
                   "Name recorded as split.json's mask_source, e.g. oracle for a synthetic "
                   "capture's exact masks (default: coco_json for a .json file, else external).");
  parser.AddString("dataset", &f.dataset, "Dataset name in split.json (default: folder name).");
  parser.AddString("sensors", &f.sensors, "Comma list of camera ids (default: all cameras).");
  parser.AddChoice("timestamp-unit", &f.timestamp_unit, {"us", "ns", "s", "seq"},
                   "What kapture timestamps are (seq: sequence numbers, no time).");
  parser.AddString(
      "world-up", &f.world_up,
      "World up vector X,Y,Z in the kapture world frame (default: unknown; the "
      "normal-guided scale loss and the spatial matcher's ignore-z need it; `dnd synth` "
      "prints its capture's).");
  parser.AddString("world-up-from", &f.world_up_from,
                   "JSON file whose world_up [x, y, z] is --world-up (a synthetic capture's "
                   "oracle/scene.json).");
  parser.AddDouble("max-pose-gap", &f.max_pose_gap_s,
                   "Largest gap between trajectory rows that is interpolated, seconds.");
  parser.AddChoice("gt-source", &f.gt_source, {"auto", "lidar", "depth", "none"},
                   "Where ground truth comes from.");
  parser.AddString("lidar-sensors", &f.lidar_sensors, "Comma list of LiDAR / depth sensor ids.");
  parser.AddDouble("lidar-window", &f.lidar_window_s,
                   "Total accumulation window around the image time, seconds.");
  parser.AddChoice("gt-occlusion", &f.gt_occlusion, {"surface", "disc"},
                   "Hide LiDAR points behind each sweep's triangulated surface as well as the "
                   "disc z-buffer, or the disc z-buffer and surrounded test only.");
  parser.AddChoice("gt-person", &f.gt_person, {"cluster+fill", "cluster", "none"},
                   "With --masks, keep on each person instance only its nearest depth cluster "
                   "of LiDAR points, and fill its empty pixels from its own surface.");
  parser.AddDouble("gt-person-max-width", &f.gt_person_max_width_m,
                   "--gt-person: widest a person is, metres; an instance's LiDAR points farther "
                   "than focal * this / its widest row's pixels are not the person (0 = off).");
  parser.AddDouble("gt-person-max-height", &f.gt_person_max_height_m,
                   "--gt-person: tallest a person is, metres; the same bound from the rows its "
                   "mask spans (0 = off).");
  parser.AddDouble("gt-near-window", &f.gt_near_window_s,
                   "Total window around the image time, seconds, within which LiDAR points count "
                   "on person pixels and outside which points in front of the near-time surface "
                   "are dropped as transient (0 = off).");
  parser.AddDouble("gt-skirt", &f.gt_skirt,
                   "How far into the band beside each LiDAR silhouette (between the last "
                   "foreground and first background return) the foreground is assumed to reach "
                   "when hiding other viewpoints' points, 0-1 (0 = off).");
  parser.AddInt("gt-edge-points", &f.gt_edge_points,
                "LiDAR: a pixel within --gt-edge-radius of a discontinuity of the record surfaces "
                "keeps its depth only with this many agreeing points (0 = off).");
  parser.AddInt("gt-edge-radius", &f.gt_edge_radius_px, "--gt-edge-points: radius, pixels.");
  parser.AddDouble("gt-edge-jump", &f.gt_edge_jump,
                   "--gt-edge-points: relative depth step of a discontinuity.");
  parser.AddDouble("gt-edge-angle", &f.gt_edge_angle_deg,
                   "Surface mesh: smallest angle between an edge and the farther beam, degrees; "
                   "smaller angles are depth discontinuities.");
  parser.AddDouble("depth-window", &f.depth_window_s,
                   "Depth cameras (--gt-source depth): total window around the image time in "
                   "which each sensor's nearest frame (see --depth-time) is registered as a "
                   "surface, seconds.");
  parser.AddChoice("depth-time", &f.depth_time, {"nearest", "interpolate"},
                   "Depth cameras: register each sensor's frame nearest in time, or also the "
                   "frame on the other side of the image time and blend the two to it.");
  parser.AddDouble("depth-time-margin", &f.depth_time_margin,
                   "--depth-time interpolate: largest relative difference between the two "
                   "frames' depths at a pixel that is blended (else the nearest frame's).");
  parser.AddDouble("occlusion-tolerance", &f.occlusion_tolerance,
                   "Relative depth margin of the ground-truth occlusion test (negative: 0.06 "
                   "with --gt-occlusion surface, 0.03 with disc).");
  parser.AddDouble("zbuffer-radius", &f.zbuffer_radius_px,
                   "Ground-truth z-buffer disc radius in pixels.");
  parser.AddDouble("occlusion-radius", &f.occlusion_radius_px,
                   "Ground-truth 'surrounded by nearer points' test radius in pixels (0 = off).");
  parser.AddDouble("min-depth", &f.min_depth_m, "Ground-truth minimum depth, metres.");
  parser.AddDouble("max-depth", &f.max_depth_m, "Ground-truth maximum depth, metres.");
  parser.AddInt("max-width", &f.max_width, "Downscale written images to this width (0 = raw).");
  parser.AddChoice("sparse-source", &f.sparse, {"colmap", "kapture", "none"},
                   "Where sparse input comes from (kapture: the capture's "
                   "points3d/observations).");
  parser.AddAlias("sparse", "sparse-source");
  parser.AddChoice("sparse-points", &f.sparse_points, {"track", "all"},
                   "Points observed in the image (track) or z-buffer + splat (all).");
  parser.AddDouble("splat-radius", &f.splat_radius_px, "Splat radius for --sparse-points all.");
  parser.AddFlag("keep-dynamic-points", &f.keep_dynamic_points,
                 "Keep model points that any image observes on a person mask.");
  parser.AddInt("min-track-length", &f.min_track_length,
                "Drop COLMAP points observed in fewer images.");
  parser.AddDouble("min-tri-angle", &f.min_tri_angle_deg,
                   "Drop COLMAP points with a smaller largest triangulation angle, degrees.");
  parser.AddChoice("scale", &f.scale, {"metric", "relative"}, "The unit of the capture's poses.");
  parser.AddString("colmap-model", &f.colmap_model, "Reuse this COLMAP model folder.");
  parser.AddString("colmap-binary", &f.colmap_binary, "The COLMAP executable.");
  parser.AddChoice("map-images", &f.map_images, {"all", "train"}, "Images that build the model.");
  parser.AddChoice("matcher", &f.matcher, {"sequential", "exhaustive", "spatial"},
                   "COLMAP matcher (empty: sequential for timed captures).");
  parser.AddInt("max-features", &f.max_features, "SIFT features per image.");
  parser.AddInt("colmap-max-image-size", &f.colmap_max_image_size,
                "SiftExtraction.max_image_size (0 = COLMAP's default).");
  parser.AddInt("sift-first-octave", &f.sift_first_octave,
                "SiftExtraction.first_octave (-1 = COLMAP's default, 2x upsampled, ~3x slower).");
  parser.AddInt("sequential-overlap", &f.sequential_overlap, "Sequential matching overlap.");
  parser.AddFlag("colmap-verbose", &f.colmap_verbose, "Print the end of every COLMAP log.");
  parser.AddString("test-list", &f.test_list, "File of frame ids or image paths that are test.");
  parser.AddString("test-sequences", &f.test_sequences, "Comma list of sensors that are test.");
  parser.AddString("test-time-range", &f.test_time_range,
                   "START,END raw timestamps (inclusive) that are test.");
  parser.AddDouble("test-last-share", &f.test_last_share,
                   "The last share (0..1) of the distinct image times is test (0: not used).");
  parser.AddInt("test-every", &f.test_every,
                "Every N-th distinct image time is test (k % N == N / 2), all cameras of it: "
                "queries inside the mapped walk (0: not used).");
  parser.AddInt("threads", &f.threads, "Worker threads.");
  parser.AddInt("frames-per-camera", &f.max_frames,
                "Only the first N frames of each camera (0 = all).");
  parser.AddAlias("max-frames", "frames-per-camera");
  parser.AddChoice("stage", &f.stage, {"all", "model", "frames", "merge"},
                   "The part of a sharded run (all: everything in one process).");
  parser.AddString("shard", &f.shard,
                   "I/N for --stage frames: this job's shard, 0 <= I < N (contiguous blocks of "
                   "the full frame list).");
  parser.AddFlag("quiet", &f.quiet, "No progress output.");
  if (!parser.Parse(args)) return 0;
  if (f.quiet) Progress::SetQuiet(true);
  const KaptureIngestOptions options = f.Check();
  Provenance provenance = Provenance::ForCurrentProcess();
  provenance.options = parser.Values();
  const KaptureIngestSummary summary = IngestKapture(options, provenance);
  const char* what = options.stage == "model"    ? "plan written (shards/plan.json)"
                     : options.stage == "frames" ? "shard written (shards/)"
                                                 : "split written";
  std::printf("%s: %s\n%s", options.out.string().c_str(), what, summary.ToText().c_str());
  return 0;
}

}  // namespace dnd
