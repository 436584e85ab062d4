#include "ingest/tum/tum_ingest.h"

#include <cstdio>

#include <nlohmann/json.hpp>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include "core/pose_interpolation.h"
#include "core_io/depth_io.h"
#include "core_io/image_io.h"
#include "ingest/masks/coco_masks.h"
#include "ingest/sparsify/kinect_frame_writer.h"
#include "ingest/tum/tum_reader.h"
#include "util/error.h"
#include "util/file_util.h"
#include "util/progress.h"
#include "util/provenance.h"
#include "util/string_util.h"

#ifndef DND_INGEST_SOURCE_DIR
#define DND_INGEST_SOURCE_DIR "ingest"
#endif

namespace dnd {

namespace fs = std::filesystem;

void TumIngestOptions::Check() const {
  dnd::Check(!input_dir.empty(), "ingest tum: --input is required");
  dnd::Check(!out_dir.empty(), "ingest tum: --out is required");
  dnd::Check(partition.empty() || partition == "train" || partition == "test",
             "ingest tum: --partition must be train or test, got '", partition, "'");
  dnd::Check(max_difference_ns > 0, "ingest tum: --max-difference must be > 0");
  dnd::Check(max_pose_gap_ns > 0, "ingest tum: --max-pose-gap must be > 0");
  dnd::Check(max_neighbor_dt_ns > 0, "ingest tum: --max-neighbor-dt must be > 0");
  dnd::Check(frame_step >= 1, "ingest tum: --step must be >= 1");
  dnd::Check(max_frames >= 0, "ingest tum: --limit-frames must be >= 0");
  sift.Check();
}

fs::path DefaultTumPartitionList() {
  return fs::path(DND_INGEST_SOURCE_DIR) / "tum" / "lists" / "tum_walking_split.txt";
}

namespace {

std::string NormalizeSequenceName(const std::string& name) {
  const std::string prefix = "rgbd_dataset_";
  return StartsWith(name, prefix) ? name.substr(prefix.size()) : name;
}

}  // namespace

Partition TumPartitionFromList(const fs::path& list, const std::string& sequence) {
  const std::vector<std::string> lines = ReadLines(list);
  const std::string wanted = NormalizeSequenceName(sequence);
  for (size_t i = 0; i < lines.size(); ++i) {
    std::string_view line = lines[i];
    const size_t hash = line.find('#');
    if (hash != std::string_view::npos) line = line.substr(0, hash);
    const std::vector<std::string> fields = SplitWhitespace(line);
    if (fields.empty()) continue;
    if (fields.size() != 2 || (fields[1] != "train" && fields[1] != "test")) {
      Fail(list.string(), ":", i + 1, ": expected 'sequence train|test'");
    }
    if (NormalizeSequenceName(fields[0]) == wanted) return PartitionFromName(fields[1]);
  }
  Fail(list.string(), ": sequence '", sequence,
       "' is not listed; add it or pass --partition train|test");
}

TumCameraFile ReadTumCameraFile(const fs::path& path) {
  nlohmann::json json;
  try {
    json = nlohmann::json::parse(ReadFileToString(path));
  } catch (const nlohmann::json::exception& error) {
    Fail(path.string(), ": not valid JSON: ", error.what());
  }
  if (!json.is_object()) Fail(path.string(), ": expected a JSON object");
  const nlohmann::json& object = json.contains("camera") ? json["camera"] : json;
  Camera camera = CameraFromJson(object, path.string() + ": camera");
  const std::string problem = camera.Validate();
  if (!problem.empty()) Fail(path.string(), ": ", problem);
  if (json.contains("pixel_convention")) {
    const auto& convention = json["pixel_convention"];
    if (!convention.is_string()) Fail(path.string(), ": pixel_convention must be a string");
    if (convention == "opencv") {
      ConvertPrincipalPointFromOpenCv(&camera);
    } else if (convention != "colmap") {
      Fail(path.string(), ": pixel_convention must be 'colmap' or 'opencv'");
    }
  }
  TumCameraFile out;
  out.camera = camera;
  if (json.contains("depth_factor")) {
    const auto& factor = json["depth_factor"];
    if (!factor.is_number() || !(factor.get<double>() > 0)) {
      Fail(path.string(), ": depth_factor must be a number > 0");
    }
    out.depth_factor = factor.get<double>();
  }
  return out;
}

namespace {

// Builds remap tables that undistort images of `raw` to raw.PinholePart() (OpenCV pixel
// coordinates in the maps, as cv::remap wants them).
void UndistortionMaps(const Camera& raw, cv::Mat* map_x, cv::Mat* map_y) {
  const Camera pinhole = raw.PinholePart();
  *map_x = cv::Mat(raw.height, raw.width, CV_32FC1);
  *map_y = cv::Mat(raw.height, raw.width, CV_32FC1);
  for (int y = 0; y < raw.height; ++y) {
    for (int x = 0; x < raw.width; ++x) {
      const Eigen::Vector2d normalized = pinhole.CamFromImg(Eigen::Vector2d(x + 0.5, y + 0.5));
      const Eigen::Vector2d source = raw.ImgFromCam(normalized);
      map_x->at<float>(y, x) = static_cast<float>(source.x() - 0.5);
      map_y->at<float>(y, x) = static_cast<float>(source.y() - 0.5);
    }
  }
}

// The sequence name: --sequence, else the input folder's (or its parent's) name, normalised.
std::string ResolveSequenceName(const TumIngestOptions& options) {
  std::string sequence = options.sequence;
  const fs::path& in = options.input_dir;
  if (sequence.empty()) {
    sequence = NormalizeSequenceName(fs::absolute(in).lexically_normal().filename().string());
    if (sequence.empty())
      sequence = NormalizeSequenceName(fs::absolute(in).parent_path().filename().string());
  }
  Check(IsFileNameSafe(sequence), "ingest tum: sequence name '", sequence,
        "' is not file-name safe; pass --sequence NAME");
  return sequence;
}

// The raw images' camera (maybe distorted) and the depth factor: from --camera, else the
// sequence's published calibration; names the source in `camera_source`.
Camera ResolveRawCamera(const TumIngestOptions& options, const std::string& sequence,
                        double* depth_factor, std::string* camera_source) {
  *depth_factor = kTumDepthScale;
  if (!options.camera_file.empty()) {
    const TumCameraFile file = ReadTumCameraFile(options.camera_file);
    *depth_factor = file.depth_factor;
    *camera_source = "file:" + options.camera_file.filename().string();
    return file.camera;
  }
  const TumCalibration calibration = TumPublishedCalibration(sequence);
  *camera_source = "published_" + calibration.name;
  if (!calibration.HasDistortion()) return calibration.camera;
  const Camera& c = calibration.camera;
  const std::vector<double>& d = calibration.distortion;
  return Camera::Create(CameraModelId::kFullOpenCv, c.width, c.height,
                        {c.FocalX(), c.FocalY(), c.PrincipalX(), c.PrincipalY(), d[0], d[1], d[2],
                         d[3], d[4], 0, 0, 0});
}

// Reads the person mask of one image (COCO JSON or a PNG folder); false when there is none,
// counted in `summary`.
bool ReadTumMask(const TumIngestOptions& options, const CocoMasks* coco_masks,
                 const TumListEntry& rgb_entry, const Camera& camera, InstanceMask* mask,
                 TumIngestSummary* summary) {
  if (coco_masks != nullptr) {
    std::optional<InstanceMask> coco =
        coco_masks->ForImage(rgb_entry.path, camera.width, camera.height);
    if (!coco) {
      ++summary->frames_without_mask;
      return false;
    }
    *mask = std::move(*coco);
    return true;
  }
  if (options.masks_dir.empty()) return false;
  fs::path mask_path = options.masks_dir / rgb_entry.path;
  mask_path.replace_extension(".png");
  if (!fs::exists(mask_path)) {
    ++summary->frames_without_mask;
    return false;
  }
  *mask = ReadInstanceMask(mask_path);
  Check(mask->width == camera.width && mask->height == camera.height, mask_path.string(),
        ": mask is ", mask->width, "x", mask->height, " but the camera is ", camera.width, "x",
        camera.height);
  return true;
}

// The provenance of an ingested sequence: options, input hashes and the counts.
Provenance TumProvenance(const TumIngestOptions& options, const TumIngestSummary& summary) {
  const fs::path& in = options.input_dir;
  Provenance provenance = Provenance::ForCurrentProcess();
  provenance.options = {{"input", in.string()},
                        {"out", options.out_dir.string()},
                        {"camera", options.camera_file.string()},
                        {"masks", options.masks_dir.string()},
                        {"partition", summary.partition},
                        {"max_difference_ns", std::to_string(options.max_difference_ns)},
                        {"offset_ns", std::to_string(options.offset_ns)},
                        {"max_pose_gap_ns", std::to_string(options.max_pose_gap_ns)},
                        {"step", std::to_string(options.frame_step)},
                        {"max_keypoints", std::to_string(options.sift.max_keypoints)},
                        {"search_radius_px", std::to_string(options.sift.search_radius_px)}};
  provenance.AddInputFile("rgb.txt", in / "rgb.txt");
  provenance.AddInputFile("depth.txt", in / "depth.txt");
  provenance.AddInputFile("groundtruth.txt", in / "groundtruth.txt");
  if (!options.camera_file.empty()) provenance.AddInputFile("camera", options.camera_file);
  if (options.partition.empty()) {
    provenance.AddInputFile("partition_list", options.partition_list.empty()
                                                  ? DefaultTumPartitionList()
                                                  : options.partition_list);
  }
  provenance.versions["opencv"] = CV_VERSION;
  provenance.notes.push_back(StrCat(
      "frames written ", summary.frames_written, " of ", summary.rgb_entries, " rgb entries; ",
      summary.skipped_no_depth_match, " without depth match, ", summary.skipped_missing_rgb,
      " missing rgb, ", summary.skipped_missing_depth, " missing depth, ", summary.skipped_no_pose,
      " without pose, ", summary.skipped_by_step, " skipped by --step"));
  return provenance;
}

// Reads one frame's image and 16-bit depth (`depth_line` of `depth_list`, for errors) and
// checks that both have the camera's size.
void ReadTumImages(const fs::path& rgb_path, const fs::path& depth_path,
                   const fs::path& depth_list, int64_t depth_line, double depth_factor,
                   const Camera& camera, RgbImage* rgb_out, DepthMap* depth_out) {
  RgbImage& rgb = *rgb_out;
  DepthMap& depth = *depth_out;
  rgb = ReadRgb(rgb_path);
  try {
    DepthEncoding encoding;
    encoding.format = "png16";
    encoding.scale = depth_factor;
    depth = ReadDepth(depth_path, encoding);
  } catch (const Error& error) {
    Fail(depth_path.string(), " (", depth_list.string(), ":", depth_line, "): ", error.what());
  }
  Check(rgb.width == camera.width && rgb.height == camera.height, rgb_path.string(),
        ": image is ", rgb.width, "x", rgb.height, " but the camera is ", camera.width, "x",
        camera.height);
  Check(depth.width == camera.width && depth.height == camera.height, depth_path.string(),
        ": depth is ", depth.width, "x", depth.height, " but the camera is ", camera.width, "x",
        camera.height);
}

// split.json's fields for an ingested sequence.
SplitInfo TumSplitInfo(const TumIngestOptions& options, const TumIngestSummary& summary,
                       bool coco_masks, const DepthEncoding& depth_encoding,
                       const Camera& raw_camera, const Provenance& provenance) {
  SplitInfo info;
  info.dataset = "tum_rgbd";
  info.gt_valid_range_m = {0.1, 10.0};
  info.world_up = Eigen::Vector3d(0, 0, 1);
  info.camera_model = "PINHOLE";
  info.sparse_source = "kinect_sift";
  info.sparse_scale = "metric";
  info.pose_source = "known";
  info.mask_kind = options.masks_dir.empty() ? "none" : "instance";
  info.mask_source = "none";
  if (!options.masks_dir.empty()) {
    info.mask_source = options.mask_source;
    if (info.mask_source.empty() && coco_masks) info.mask_source = "coco_json";
    if (info.mask_source.empty()) info.mask_source = "external";
  }
  info.max_neighbor_dt_ns = options.max_neighbor_dt_ns;
  info.encodings["gt"] = depth_encoding;
  info.encodings["sparse"] = depth_encoding;
  info.provenance = nlohmann::json::parse(provenance.ToJson());
  info.extra["camera_source"] = summary.camera_source;
  info.extra["sift_max_keypoints"] = options.sift.max_keypoints;
  info.extra["sift_search_radius_px"] = options.sift.search_radius_px;
  info.extra["depth_scale"] = depth_encoding.scale;
  info.extra["raw_camera"] = CameraToJson(raw_camera);
  return info;
}

}  // namespace

TumIngestSummary IngestTum(const TumIngestOptions& options) {
  options.Check();
  const fs::path& in = options.input_dir;
  Check(fs::is_directory(in), in.string(), ": not a folder");
  const std::string sequence = ResolveSequenceName(options);
  if (fs::exists(options.out_dir / "split.json") && !options.overwrite) {
    Fail(options.out_dir.string(), ": holds a split already (pass --overwrite to replace it)");
  }

  TumIngestSummary summary;
  const std::vector<TumListEntry> rgb_list = ReadTumFileList(in / "rgb.txt");
  const std::vector<TumListEntry> depth_list = ReadTumFileList(in / "depth.txt");
  Check(fs::exists(in / "groundtruth.txt"), (in / "groundtruth.txt").string(),
        ": missing (TUM ingest needs the ground-truth trajectory)");
  const std::vector<TumPoseEntry> poses =
      ReadTumGroundtruth(in / "groundtruth.txt", &summary.pose_duplicates);
  summary.rgb_entries = static_cast<int64_t>(rgb_list.size());
  summary.depth_entries = static_cast<int64_t>(depth_list.size());
  summary.pose_entries = static_cast<int64_t>(poses.size());
  Check(!rgb_list.empty(), (in / "rgb.txt").string(), ": lists no image");
  Check(!poses.empty(), (in / "groundtruth.txt").string(), ": holds no pose");

  // Camera: the raw images' camera (maybe distorted) and the PINHOLE camera of the output.
  double depth_factor = kTumDepthScale;
  const Camera raw_camera =
      ResolveRawCamera(options, sequence, &depth_factor, &summary.camera_source);
  const Camera camera = raw_camera.PinholePart();
  cv::Mat map_x, map_y;
  if (!raw_camera.IsPinhole()) UndistortionMaps(raw_camera, &map_x, &map_y);

  const Partition partition =
      options.partition.empty()
          ? TumPartitionFromList(
                options.partition_list.empty() ? DefaultTumPartitionList() : options.partition_list,
                sequence)
          : PartitionFromName(options.partition);
  summary.partition = PartitionName(partition);

  PoseTimeline timeline;
  for (const TumPoseEntry& pose : poses) {
    timeline.Add(pose.timestamp_ns, pose.world_from_cam.Inverse());
  }

  std::vector<int64_t> rgb_times, depth_times;
  for (const auto& e : rgb_list) rgb_times.push_back(e.timestamp_ns);
  for (const auto& e : depth_list) depth_times.push_back(e.timestamp_ns);
  TumAssociationOptions association;
  association.max_difference_ns = options.max_difference_ns;
  association.offset_ns = options.offset_ns;
  const auto matches = AssociateTimestamps(rgb_times, depth_times, association);
  summary.associated = static_cast<int64_t>(matches.size());
  summary.skipped_no_depth_match = summary.rgb_entries - summary.associated;

  CreateDirectories(options.out_dir);
  KinectFrameOptions frame_options;
  frame_options.sift = options.sift;
  frame_options.depth_encoding.format = "png16";
  frame_options.depth_encoding.scale = depth_factor;

  std::vector<FrameRecord> frames;
  // --masks FILE.json: COCO instance JSON (ingest/masks/coco_masks.h) instead of PNGs.
  std::optional<CocoMasks> coco_masks;
  if (!options.masks_dir.empty() && fs::is_regular_file(options.masks_dir) &&
      options.masks_dir.extension() == ".json") {
    coco_masks = CocoMasks::Read(options.masks_dir);
  }
  Progress progress("ingest tum " + sequence, static_cast<int64_t>(matches.size()));
  for (size_t m = 0; m < matches.size(); ++m) {
    progress.Advance();
    if (options.max_frames > 0 && summary.frames_written >= options.max_frames) break;
    if (static_cast<int64_t>(m) % options.frame_step != 0) {
      ++summary.skipped_by_step;
      continue;
    }
    const TumListEntry& rgb_entry = rgb_list[matches[m].first];
    const TumListEntry& depth_entry = depth_list[matches[m].second];
    const fs::path rgb_path = in / rgb_entry.path;
    const fs::path depth_path = in / depth_entry.path;
    if (FileSizeOrMinusOne(rgb_path) <= 0) {
      ++summary.skipped_missing_rgb;
      continue;
    }
    if (FileSizeOrMinusOne(depth_path) <= 0) {
      ++summary.skipped_missing_depth;
      continue;
    }
    const std::optional<Rigid3d> cam_from_world =
        timeline.Interpolate(rgb_entry.timestamp_ns, options.max_pose_gap_ns);
    if (!cam_from_world) {
      ++summary.skipped_no_pose;
      continue;
    }
    FrameRecord frame;
    frame.timestamp_ns = rgb_entry.timestamp_ns;
    frame.id = sequence + "_" + FormatNanosecondsAsSeconds(rgb_entry.timestamp_ns, 6);
    frame.sensor_id = "rgb";
    frame.sequence = sequence;
    frame.index = static_cast<int64_t>(matches[m].first);
    frame.partition = partition;
    frame.camera = camera;
    frame.cam_from_world = cam_from_world;
    frame.extra["depth_timestamp_ns"] = depth_entry.timestamp_ns;

    RgbImage rgb;
    DepthMap depth;
    ReadTumImages(rgb_path, depth_path, in / "depth.txt", depth_entry.line, depth_factor, camera,
                  &rgb, &depth);
    InstanceMask mask;
    const bool has_mask = ReadTumMask(options, coco_masks ? &*coco_masks : nullptr, rgb_entry,
                                      camera, &mask, &summary);
    frame_options.rgb_png_to_copy.clear();
    if (!map_x.empty()) {
      cv::Mat out;
      cv::remap(AsCvMat(rgb), out, map_x, map_y, cv::INTER_LINEAR, cv::BORDER_CONSTANT);
      rgb = RgbFromCvMat(out);
      cv::remap(AsCvMat(depth), out, map_x, map_y, cv::INTER_NEAREST, cv::BORDER_CONSTANT);
      depth = DepthFromCvMat(out);
      if (has_mask) {
        cv::remap(AsCvMat(mask), out, map_x, map_y, cv::INTER_NEAREST, cv::BORDER_CONSTANT);
        mask = MaskFromCvMat(out);
      }
    } else if (ToLower(rgb_path.extension().string()) == ".png") {
      frame_options.rgb_png_to_copy = rgb_path;
    }
    SiftSparsifyStats sift_stats;
    WriteKinectFrame(options.out_dir, rgb, depth, has_mask ? &mask : nullptr, frame_options, &frame,
                     &sift_stats);
    summary.sparse_points += frame.stats.num_sparse;
    summary.keypoints_without_depth += sift_stats.num_no_depth;
    frames.push_back(std::move(frame));
    ++summary.frames_written;
  }
  progress.Finish();
  Check(!frames.empty(), in.string(), ": no frame could be ingested (", summary.associated,
        " associated, ", summary.skipped_missing_rgb, " missing rgb, ",
        summary.skipped_missing_depth, " missing depth, ", summary.skipped_no_pose,
        " without pose)");

  const Provenance provenance = TumProvenance(options, summary);

  const SplitInfo info = TumSplitInfo(options, summary, coco_masks.has_value(),
                                      frame_options.depth_encoding, raw_camera, provenance);
  provenance.WriteToDirectory(options.out_dir);
  WriteSplit(options.out_dir, info, frames);
  return summary;
}

}  // namespace dnd
