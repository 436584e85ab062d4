#include "ingest/nyu/nyu_ingest.h"

#include <algorithm>
#include <cstdio>
#include <limits>
#include <map>
#include <set>

#include <nlohmann/json.hpp>

#include "core_io/image_io.h"
#include "ingest/nyu/nyu_mat.h"
#include "ingest/nyu/nyu_raw.h"
#include "ingest/sparsify/kinect_frame_writer.h"
#include "util/error.h"
#include "util/file_util.h"
#include "util/progress.h"
#include "util/provenance.h"
#include "util/string_util.h"

namespace dnd {

namespace fs = std::filesystem;

namespace {

void CheckOutput(const fs::path& out_dir, bool overwrite) {
  if (fs::exists(out_dir / "split.json") && !overwrite) {
    Fail(out_dir.string(), ": holds a split already (pass --overwrite to replace it)");
  }
}

std::string FrameNumber(int64_t value, int width) {
  std::string text = std::to_string(value);
  if (static_cast<int>(text.size()) < width) text.insert(0, width - text.size(), '0');
  return text;
}

}  // namespace

void NyuLabeledIngestOptions::Check() const {
  dnd::Check(!mat_file.empty(), "ingest nyu: --input is required");
  dnd::Check(!out_dir.empty(), "ingest nyu: --out is required");
  dnd::Check(gt == "filled" || gt == "raw", "ingest nyu: --gt must be filled or raw, got '", gt,
             "'");
  dnd::Check(max_frames >= 0, "ingest nyu: --limit-frames must be >= 0");
  sift.Check();
}

NyuLabeledIngestSummary IngestNyuLabeled(const NyuLabeledIngestOptions& options) {
  options.Check();
  CheckOutput(options.out_dir, options.overwrite);
  const fs::path splits_file = options.splits_file.empty()
                                   ? options.mat_file.parent_path() / "splits.mat"
                                   : options.splits_file;
  Check(fs::exists(splits_file), splits_file.string(),
        ": the official split file is missing (pass --splits FILE)");
  const NyuLabeledFile file(options.mat_file);
  const NyuSplits splits = ReadNyuSplits(splits_file);
  NyuLabeledIngestSummary summary;
  summary.frames_in_file = file.size();
  std::map<int64_t, Partition> partition_of;
  auto assign = [&](const std::vector<int64_t>& indices, Partition partition, const char* name) {
    for (int64_t index : indices) {
      if (index >= file.size()) {
        Fail(splits_file.string(), ": ", name, " lists frame ", index + 1, " but ",
             options.mat_file.string(), " has ", file.size(), " frames");
      }
      if (!partition_of.emplace(index, partition).second) {
        Fail(splits_file.string(), ": frame ", index + 1, " is listed twice");
      }
    }
  };
  assign(splits.train, Partition::kTrain, "trainNdxs");
  assign(splits.test, Partition::kTest, "testNdxs");
  summary.person_label = file.FindClass("person");

  Camera camera = NyuToolboxCalibration().rgb_camera;
  if (file.width() != camera.width || file.height() != camera.height) {
    camera = camera.Rescaled(file.width(), file.height());
  }
  KinectFrameOptions frame_options;
  frame_options.sift = options.sift;
  frame_options.depth_encoding = DepthEncoding();
  CreateDirectories(options.out_dir);
  std::vector<FrameRecord> frames;
  const int64_t total =
      options.max_frames > 0 ? std::min(options.max_frames, file.size()) : file.size();
  Progress progress("ingest nyu labelled", total);
  for (int64_t i = 0; i < total; ++i) {
    progress.Advance();
    const auto it = partition_of.find(i);
    if (it == partition_of.end()) {
      ++summary.unlisted;
      continue;
    }
    FrameRecord frame;
    frame.id = "nyu_" + FrameNumber(i + 1, 4);
    frame.sensor_id = "kinect_rgb";
    frame.sequence = frame.id;
    frame.index = i;
    frame.partition = it->second;
    frame.camera = camera;
    const RgbImage rgb = file.ReadImage(i);
    const DepthMap raw = file.ReadRawDepth(i);
    const DepthMap gt = options.gt == "raw" ? raw : file.ReadDepth(i);
    InstanceMask mask;
    if (summary.person_label > 0) mask = file.ReadClassMask(i, summary.person_label);
    WriteKinectFrame(options.out_dir, rgb, gt, summary.person_label > 0 ? &mask : nullptr,
                     frame_options, &frame, nullptr, &raw);
    (frame.partition == Partition::kTrain ? summary.train : summary.test) += 1;
    if (frame.stats.num_people > 0) ++summary.frames_with_people;
    summary.sparse_points += frame.stats.num_sparse;
    frames.push_back(std::move(frame));
    ++summary.frames_written;
  }
  progress.Finish();
  Check(!frames.empty(), options.mat_file.string(), ": no frame was ingested");

  Provenance provenance = Provenance::ForCurrentProcess();
  provenance.options = {{"input", options.mat_file.string()},
                        {"splits", splits_file.string()},
                        {"gt", options.gt},
                        {"max_frames", std::to_string(options.max_frames)},
                        {"max_keypoints", std::to_string(options.sift.max_keypoints)}};
  provenance.AddInputFile("labeled_mat", options.mat_file);
  provenance.AddInputFile("splits_mat", splits_file);
  provenance.notes.push_back(StrCat("frames written ", summary.frames_written, " (train ",
                                    summary.train, ", test ", summary.test, "), unlisted ",
                                    summary.unlisted, "; person label ", summary.person_label));
  SplitInfo info;
  info.dataset = "nyu_depth_v2_labeled";
  info.gt_valid_range_m = {0.1, 10.0};
  info.world_up.reset();
  info.camera_model = "PINHOLE";
  info.sparse_source = "kinect_sift";
  info.pose_source = "none";
  info.mask_kind = summary.person_label > 0 ? "instance" : "none";
  info.mask_source = summary.person_label > 0 ? "nyu_labels" : "none";
  info.encodings["gt"] = frame_options.depth_encoding;
  info.encodings["sparse"] = frame_options.depth_encoding;
  info.provenance = nlohmann::json::parse(provenance.ToJson());
  info.extra["gt_variable"] = options.gt == "raw" ? "rawDepths" : "depths";
  info.extra["sparse_from_variable"] = "rawDepths";
  info.extra["person_label"] = summary.person_label;
  info.extra["camera_source"] = "nyu_toolbox_camera_params";
  info.extra["crop"] = "none (ingest never crops; eigen_matlab / eigen_py are evaluation options)";
  provenance.WriteToDirectory(options.out_dir);
  WriteSplit(options.out_dir, info, frames);
  return summary;
}

void NyuRawIngestOptions::Check() const {
  dnd::Check(!input_dir.empty(), "ingest nyu: --input is required");
  dnd::Check(!out_dir.empty(), "ingest nyu: --out is required");
  dnd::Check(step >= 1, "ingest nyu: --step must be >= 1");
  dnd::Check(max_sync_difference_ns > 0, "ingest nyu: --max-sync-difference must be > 0");
  dnd::Check(partition == "train" || partition == "test",
             "ingest nyu: --partition must be train or test");
  dnd::Check(max_neighbor_dt_ns > 0, "ingest nyu: --max-neighbor-dt must be > 0");
  dnd::Check(max_frames >= 0, "ingest nyu: --limit-frames must be >= 0");
  sift.Check();
  pnp.Check();
}

namespace {

struct RawFile {
  NyuRawFileName name;
  fs::path path;
};

bool HasDepthDumps(const fs::path& dir) {
  std::error_code ec;
  for (const auto& entry : fs::directory_iterator(dir, ec)) {
    const auto parsed = ParseNyuRawFileName(entry.path().filename().string());
    if (parsed && parsed->kind == 'd') return true;
  }
  return false;
}

// The scene folders of a raw dump: the input itself when it holds depth dumps, else its
// subfolders that do, sorted; throws dnd::Error when there is none.
std::vector<fs::path> FindRawScenes(const fs::path& input_dir) {
  std::vector<fs::path> scenes;
  if (HasDepthDumps(input_dir)) {
    scenes.push_back(input_dir);
  } else {
    for (const auto& entry : fs::directory_iterator(input_dir)) {
      if (entry.is_directory() && HasDepthDumps(entry.path())) scenes.push_back(entry.path());
    }
    std::sort(scenes.begin(), scenes.end());
  }
  Check(!scenes.empty(), input_dir.string(),
        ": no raw dump (d-<time>-<frame>.pgm) in it or its subfolders");
  return scenes;
}

// Lists one scene's colour and depth dumps by time and synchronises them as the toolbox's
// get_synched_frames.m does: each depth frame takes the nearest colour frame (the pointer only
// advances), dropped beyond `max_sync_difference_ns`. Returns (depth, rgb) index pairs; counts
// into `summary`.
std::vector<std::pair<size_t, size_t>> ListAndSyncScene(const fs::path& scene_dir,
                                                        int64_t max_sync_difference_ns,
                                                        std::vector<RawFile>* rgb_files,
                                                        std::vector<RawFile>* depth_files,
                                                        NyuRawIngestSummary* summary) {
  for (const auto& entry : fs::directory_iterator(scene_dir)) {
    if (!entry.is_regular_file()) continue;
    const auto parsed = ParseNyuRawFileName(entry.path().filename().string());
    if (!parsed || parsed->kind == 'a') {
      ++summary->other_files;
      continue;
    }
    (parsed->kind == 'r' ? rgb_files : depth_files)->push_back({*parsed, entry.path()});
  }
  auto by_time = [](const RawFile& a, const RawFile& b) {
    if (a.name.timestamp_ns != b.name.timestamp_ns) {
      return a.name.timestamp_ns < b.name.timestamp_ns;
    }
    return a.path < b.path;
  };
  std::sort(rgb_files->begin(), rgb_files->end(), by_time);
  std::sort(depth_files->begin(), depth_files->end(), by_time);
  summary->rgb_files += static_cast<int64_t>(rgb_files->size());
  summary->depth_files += static_cast<int64_t>(depth_files->size());
  std::vector<std::pair<size_t, size_t>> synced;  // (depth, rgb)
  if (rgb_files->empty()) {
    summary->skipped_sync += static_cast<int64_t>(depth_files->size());
    return synced;
  }
  const std::vector<RawFile>& rgb = *rgb_files;
  size_t j = 0;
  for (size_t d = 0; d < depth_files->size(); ++d) {
    const int64_t t = (*depth_files)[d].name.timestamp_ns;
    while (j + 1 < rgb.size() &&
           std::llabs(rgb[j + 1].name.timestamp_ns - t) <= std::llabs(rgb[j].name.timestamp_ns - t)) {
      ++j;
    }
    if (std::llabs(rgb[j].name.timestamp_ns - t) > max_sync_difference_ns) {
      ++summary->skipped_sync;
      continue;
    }
    synced.emplace_back(d, j);
  }
  summary->synced += static_cast<int64_t>(synced.size());
  return synced;
}

// The provenance of a raw-dump ingest: options and counts.
Provenance NyuRawProvenance(const NyuRawIngestOptions& options,
                            const NyuRawIngestSummary& summary) {
  Provenance provenance = Provenance::ForCurrentProcess();
  provenance.options = {
      {"input", options.input_dir.string()},
      {"step", std::to_string(options.step)},
      {"partition", options.partition},
      {"max_sync_difference_ns", std::to_string(options.max_sync_difference_ns)},
      {"max_keypoints", std::to_string(options.sift.max_keypoints)},
      {"pnp_min_inliers", std::to_string(options.pnp.min_inliers)},
      {"pnp_reprojection_error_px", std::to_string(options.pnp.reprojection_error_px)}};
  provenance.versions["opencv"] = CV_VERSION;
  provenance.notes.push_back(
      StrCat(summary.scenes, " scenes, ", summary.depth_files, " depth / ", summary.rgb_files,
             " colour dumps, ", summary.synced, " synchronised, every ", options.step,
             "th kept: ", summary.kept_after_step, ", written ", summary.frames_written,
             "; PnP ok ", summary.pnp_ok, ", failed ", summary.pnp_failed, ", inliers min ",
             summary.inliers_min, " mean ", summary.inliers_mean));
  return provenance;
}

// split.json's fields for a raw-dump ingest.
SplitInfo NyuRawSplitInfo(const NyuRawIngestOptions& options, const DepthEncoding& depth_encoding,
                          const Provenance& provenance) {
  SplitInfo info;
  info.dataset = "nyu_depth_v2_raw";
  info.gt_valid_range_m = {0.1, 10.0};
  info.world_up.reset();
  info.camera_model = "PINHOLE";
  info.sparse_source = "kinect_sift";
  info.pose_source = "pnp_chain";
  info.mask_kind = "none";
  info.mask_source = "none";
  info.max_neighbor_dt_ns = options.max_neighbor_dt_ns;
  info.encodings["gt"] = depth_encoding;
  info.encodings["sparse"] = depth_encoding;
  info.provenance = nlohmann::json::parse(provenance.ToJson());
  info.extra["camera_source"] = "nyu_toolbox_camera_params";
  info.extra["frame_step"] = options.step;
  info.extra["crop"] = "none (ingest never crops; eigen_matlab / eigen_py are evaluation options)";
  return info;
}

}  // namespace

NyuRawIngestSummary IngestNyuRaw(const NyuRawIngestOptions& options) {
  options.Check();
  CheckOutput(options.out_dir, options.overwrite);
  Check(fs::is_directory(options.input_dir), options.input_dir.string(), ": not a folder");
  const std::vector<fs::path> scenes = FindRawScenes(options.input_dir);

  NyuRawIngestSummary summary;
  summary.scenes = static_cast<int64_t>(scenes.size());
  const NyuCalibration calibration = NyuToolboxCalibration();
  const NyuDepthRegistration registration(calibration);
  const Camera& camera = calibration.rgb_camera;
  KinectFrameOptions frame_options;
  frame_options.sift = options.sift;
  frame_options.depth_encoding = DepthEncoding();
  CreateDirectories(options.out_dir);
  std::vector<FrameRecord> frames;
  int64_t inlier_sum = 0;
  summary.inliers_min = std::numeric_limits<int64_t>::max();
  const Partition partition = PartitionFromName(options.partition);

  for (const fs::path& scene_dir : scenes) {
    const std::string scene = scene_dir.filename().string();
    Check(IsFileNameSafe(scene), scene_dir.string(), ": scene folder name is not file-name safe");
    std::vector<RawFile> rgb_files, depth_files;
    const std::vector<std::pair<size_t, size_t>> synced =
        ListAndSyncScene(scene_dir, options.max_sync_difference_ns, &rgb_files, &depth_files,
                         &summary);
    if (rgb_files.empty()) continue;

    // A chain is a run of kept frames linked by successful PnP; `chain_open` says whether the
    // previous kept frame can start the next link.
    int chain = -1;
    bool chain_open = false;
    PnpFeatures previous_features;
    DepthMap previous_depth;
    Rigid3d previous_cam_from_world;
    Progress progress("ingest nyu raw " + scene,
                      (static_cast<int64_t>(synced.size()) + options.step - 1) / options.step);
    for (size_t s = 0; s < synced.size(); s += options.step) {
      progress.Advance();
      if (options.max_frames > 0 && summary.frames_written >= options.max_frames) break;
      ++summary.kept_after_step;
      const RawFile& depth_file = depth_files[synced[s].first];
      const RawFile& rgb_file = rgb_files[synced[s].second];
      RgbImage rgb_raw;
      DepthMap depth_raw;
      try {
        rgb_raw = ReadRgb(rgb_file.path);
        depth_raw = ReadNyuRawDepth(depth_file.path);
      } catch (const Error& error) {
        std::fprintf(stderr, "warning: skipping %s: %s\n", depth_file.path.string().c_str(),
                     error.what());
        ++summary.skipped_unreadable;
        chain_open = false;  // a gap breaks the chain
        continue;
      }
      if (rgb_raw.width != camera.width || rgb_raw.height != camera.height ||
          depth_raw.width != camera.width || depth_raw.height != camera.height) {
        std::fprintf(stderr, "warning: skipping %s: not 640x480\n",
                     depth_file.path.string().c_str());
        ++summary.skipped_unreadable;
        chain_open = false;
        continue;
      }
      const RgbImage rgb = registration.UndistortRgb(rgb_raw);
      const DepthMap depth = registration.Register(depth_raw);
      const PnpFeatures features = ExtractPnpFeatures(rgb, options.pnp);

      FrameRecord frame;
      frame.id = scene + "_" + FrameNumber(static_cast<int64_t>(s), 6);
      frame.sensor_id = "kinect_rgb";
      frame.index = static_cast<int64_t>(s);
      frame.timestamp_ns = rgb_file.name.timestamp_ns;
      frame.partition = partition;
      frame.camera = camera;
      frame.extra["raw_rgb"] = rgb_file.path.filename().string();
      frame.extra["raw_depth"] = depth_file.path.filename().string();
      frame.extra["depth_timestamp_ns"] = depth_file.name.timestamp_ns;
      Rigid3d cam_from_world;  // identity: a new chain's first camera is its world
      bool continues = false;
      if (chain_open) {
        const PnpResult pnp = EstimatePoseFromPrevious(previous_features, previous_depth, features,
                                                       camera, options.pnp);
        frame.extra["pnp_matches"] = pnp.num_with_depth;
        frame.extra["pnp_inliers"] = pnp.num_inliers;
        if (pnp.ok) {
          ++summary.pnp_ok;
          inlier_sum += pnp.num_inliers;
          summary.inliers_min = std::min<int64_t>(summary.inliers_min, pnp.num_inliers);
          cam_from_world = pnp.tp_from_t * previous_cam_from_world;
          continues = true;
        } else {
          ++summary.pnp_failed;
          frame.extra["pnp_failure"] = pnp.failure;
        }
      }
      if (!continues) ++chain;
      frame.sequence = chain == 0 ? scene : scene + "_c" + std::to_string(chain);
      frame.cam_from_world = cam_from_world;
      WriteKinectFrame(options.out_dir, rgb, depth, nullptr, frame_options, &frame);
      summary.sparse_points += frame.stats.num_sparse;
      previous_features = features;
      previous_depth = depth;
      previous_cam_from_world = cam_from_world;
      chain_open = true;
      frames.push_back(std::move(frame));
      ++summary.frames_written;
    }
    progress.Finish();
  }
  Check(!frames.empty(), options.input_dir.string(), ": no frame was ingested (",
        summary.depth_files, " depth dumps, ", summary.synced, " synchronised, ",
        summary.skipped_unreadable, " unreadable)");
  if (summary.pnp_ok == 0) summary.inliers_min = 0;
  summary.inliers_mean = summary.pnp_ok > 0 ? static_cast<double>(inlier_sum) / summary.pnp_ok : 0;
  std::set<std::string> sequences;
  for (const FrameRecord& frame : frames) sequences.insert(frame.sequence);
  summary.sequences = static_cast<int64_t>(sequences.size());

  const Provenance provenance = NyuRawProvenance(options, summary);
  const SplitInfo info = NyuRawSplitInfo(options, frame_options.depth_encoding, provenance);
  provenance.WriteToDirectory(options.out_dir);
  WriteSplit(options.out_dir, info, frames);
  return summary;
}

}  // namespace dnd
