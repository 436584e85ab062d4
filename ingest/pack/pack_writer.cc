#include "ingest/pack/pack_writer.h"

#include <opencv2/imgproc.hpp>
#include <opencv2/video/tracking.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <map>
#include <set>
#include <utility>

#include "core/image.h"
#include "core/split.h"
#include "core_io/depth_io.h"
#include "core_io/image_io.h"
#include "ingest/pack/flo_io.h"
#include "pack/pack_format.h"
#include "pack/pack_shard_writer.h"
#include "util/error.h"
#include "util/file_util.h"
#include "util/npy.h"
#include "util/progress.h"
#include "util/provenance.h"
#include "util/unit_lock.h"

namespace dnd {
namespace {

namespace fs = std::filesystem;

bool IsTrainDerived(const FrameRecord& frame) {
  return frame.partition == Partition::kTrain ||
         (frame.partition == Partition::kContext && frame.context_of == Partition::kTrain);
}

cv::Mat ResizeRgb(const RgbImage& image, int width, int height) {
  RgbImage copy = image;
  cv::Mat source = AsCvMat(copy);
  cv::Mat out;
  const bool shrink = width <= image.width && height <= image.height;
  cv::resize(source, out, cv::Size(width, height), 0, 0,
             shrink ? cv::INTER_AREA : cv::INTER_LINEAR);
  return out.clone();
}

// Reads a .flo file and returns its flow resized to width x height (CV_32FC2) with the vectors
// scaled per axis; unknown vectors become 0 first and are added to `unknown`. Throws dnd::Error
// naming the file for a bad file or a vector beyond float16 (65504 pixels).
cv::Mat ImportFlo(const fs::path& path, int width, int height, int64_t* unknown) {
  FlowField flo = ReadFlo(path);
  for (float& value : flo.uv) {
    if (!std::isfinite(value) || std::abs(value) > kFloUnknownThreshold) {
      value = 0.0f;
      ++*unknown;
    }
  }
  const cv::Mat source(flo.height, flo.width, CV_32FC2, flo.uv.data());
  cv::Mat out;
  const bool shrink = width <= flo.width && height <= flo.height;
  cv::resize(source, out, cv::Size(width, height), 0, 0,
             shrink ? cv::INTER_AREA : cv::INTER_LINEAR);
  const float sx = static_cast<float>(width) / static_cast<float>(flo.width);
  const float sy = static_cast<float>(height) / static_cast<float>(flo.height);
  for (int y = 0; y < height; ++y) {
    cv::Vec2f* row = out.ptr<cv::Vec2f>(y);
    for (int x = 0; x < width; ++x) {
      row[x][0] *= sx;
      row[x][1] *= sy;
      Check(std::abs(row[x][0]) <= 65504.0f && std::abs(row[x][1]) <= 65504.0f, path.string(),
            ": flow (", row[x][0], ", ", row[x][1], ") at pack pixel (", x, ", ", y,
            ") exceeds the float16 range of a pack");
    }
  }
  return out;
}

// Which split frames a pack holds: the centres, then the context neighbours they need.
struct PackPlan {
  // Split indices of the centres, in pack order.
  std::vector<size_t> centres;
  // Split indices of every pack frame (centres first).
  std::vector<size_t> pack_frames;
  // Split index -> pack index.
  std::map<size_t, int32_t> pack_index;
  // Per centre: split indices of the neighbours t-1, t+1 that the pack uses (-1: none).
  std::vector<std::array<int64_t, 2>> centre_neighbours;
};

// Chooses the centres (evenly spaced when options.max_frames limits them) and, for a training
// pack, the train-derived neighbours with poses; counts refusals into `summary`.
PackPlan PlanPack(const Split& split, const PackOptions& options, PackSummary* summary) {
  const bool train = options.partition == "train";
  const Partition wanted = train ? Partition::kTrain : Partition::kTest;
  std::vector<size_t> all_centres;
  for (size_t i = 0; i < split.frames.size(); ++i) {
    if (split.frames[i].partition != wanted) continue;
    const FrameRecord& frame = split.frames[i];
    const bool has_sparse = options.sparse_variant.empty()
                                ? !frame.sparse.empty()
                                : frame.sparse_variants.count(options.sparse_variant) > 0;
    if (options.skip_without_sparse && !has_sparse) {
      ++summary->centres_skipped_without_sparse;
      continue;
    }
    all_centres.push_back(i);
  }
  Check(!all_centres.empty(), options.split_dir, ": no ", options.partition, " frames to pack",
        options.skip_without_sparse ? " with sparse input" : "");
  PackPlan plan;
  plan.centres = all_centres;
  if (options.max_frames > 0 && static_cast<int64_t>(all_centres.size()) > options.max_frames) {
    plan.centres.clear();
    for (int64_t k = 0; k < options.max_frames; ++k) {
      plan.centres.push_back(all_centres[static_cast<size_t>(
          k * static_cast<int64_t>(all_centres.size()) / options.max_frames)]);
    }
  }
  plan.pack_frames = plan.centres;
  for (size_t k = 0; k < plan.centres.size(); ++k) {
    plan.pack_index[plan.centres[k]] = static_cast<int32_t>(k);
  }
  plan.centre_neighbours.assign(plan.centres.size(), {-1, -1});
  if (!train) return plan;
  for (size_t k = 0; k < plan.centres.size(); ++k) {
    const FrameRecord& frame = split.frames[plan.centres[k]];
    const std::array<int64_t, 2> nb = split.Neighbors(plan.centres[k]);
    for (int s = 0; s < 2; ++s) {
      if (nb[s] < 0) continue;
      const FrameRecord& other = split.frames[static_cast<size_t>(nb[s])];
      if (!IsTrainDerived(other)) {
        ++summary->neighbours_refused_test;
        continue;
      }
      if (!frame.cam_from_world || !other.cam_from_world) {
        ++summary->neighbours_without_pose;
        continue;
      }
      plan.centre_neighbours[k][s] = nb[s];
      if (plan.pack_index.count(static_cast<size_t>(nb[s])) == 0) {
        plan.pack_index[static_cast<size_t>(nb[s])] = static_cast<int32_t>(plan.pack_frames.size());
        plan.pack_frames.push_back(static_cast<size_t>(nb[s]));
      }
      ++summary->neighbours_used;
    }
  }
  return plan;
}

// Checks that every .flo file the pack needs exists, before anything is read or written.
void CheckFloFiles(const Split& split, const PackPlan& plan, const PackOptions& options,
                   const PackSummary& summary) {
  Check(fs::is_directory(options.flow_dir), "--flow-dir ", options.flow_dir, ": no such folder");
  int64_t missing = 0;
  std::string first_missing;
  for (size_t k = 0; k < plan.centres.size(); ++k) {
    for (int s = 0; s < 2; ++s) {
      if (plan.centre_neighbours[k][s] < 0) continue;
      const fs::path path =
          fs::path(options.flow_dir) /
          PackFloFileName(split.frames[plan.centres[k]].id,
                          split.frames[static_cast<size_t>(plan.centre_neighbours[k][s])].id);
      if (fs::is_regular_file(path)) continue;
      if (missing++ == 0) first_missing = path.string();
    }
  }
  Check(missing == 0, first_missing, ": no such .flo file (--flow-dir needs ",
        "<centre id>_to_<neighbour id>.flo for every centre and neighbour used; ", missing, " of ",
        summary.neighbours_used, " missing)");
}

// The manifest of the planned pack (sparse_depth_m is filled once the points are written).
PackManifest MakeManifest(const Split& split, const std::string& split_hash,
                          const PackOptions& options, const PackPlan& plan) {
  const SplitInfo& info = split.info;
  PackManifest manifest;
  manifest.partition = options.partition;
  manifest.width = options.width;
  manifest.height = options.height;
  manifest.dataset = info.dataset;
  manifest.split_dir = options.split_dir;
  manifest.split_sha256 = split_hash;
  manifest.sparse_variant = options.sparse_variant;
  manifest.sparse_scale = options.sparse_variant.empty()
                              ? info.sparse_scale
                              : info.sparse_variants.at(options.sparse_variant).scale;
  manifest.mask_kind = info.mask_kind;
  manifest.mask_source = info.mask_source;
  manifest.flow_method = options.partition != "train" || !options.flow
                             ? "none"
                             : (!options.flow_dir.empty() ? "flo_import" : "dis_medium");
  if (info.world_up) {
    manifest.world_up =
        std::array<double, 3>{info.world_up->x(), info.world_up->y(), info.world_up->z()};
  }
  manifest.depth_valid_range_m = info.gt_valid_range_m;
  manifest.frames_per_shard = options.frames_per_shard;
  manifest.centre_count = static_cast<int64_t>(plan.centres.size());
  for (size_t i : plan.pack_frames) manifest.frame_ids.push_back(split.frames[i].id);
  return manifest;
}

// The whole-pack fields of pack frame `p`: intrinsics at W x H, neighbours and their relative
// poses (centres only), and world up in the camera frame.
PackFrameInfo MakeFrameInfo(const Split& split, const PackPlan& plan, int64_t p, int w, int h) {
  const FrameRecord& frame = split.frames[plan.pack_frames[static_cast<size_t>(p)]];
  const int64_t centres = static_cast<int64_t>(plan.centres.size());
  PackFrameInfo frame_info;
  frame_info.is_centre = p < centres;
  frame_info.source_size = {frame.camera.width, frame.camera.height};
  const Camera camera = frame.camera.PinholePart().Rescaled(w, h);
  frame_info.intrinsics = {camera.FocalX(), camera.FocalY(), camera.PrincipalX(),
                           camera.PrincipalY()};
  for (int s = 0; s < 2; ++s) {
    if (p >= centres || plan.centre_neighbours[static_cast<size_t>(p)][s] < 0) continue;
    const size_t other_index = static_cast<size_t>(plan.centre_neighbours[static_cast<size_t>(p)][s]);
    const FrameRecord& other = split.frames[other_index];
    frame_info.neighbors[s] = plan.pack_index.at(other_index);
    const Eigen::Matrix<double, 3, 4> m =
        RelativePose(*frame.cam_from_world, *other.cam_from_world).ToMatrix3x4();
    for (int r = 0; r < 3; ++r) {
      for (int c = 0; c < 4; ++c) frame_info.tp_from_t[s][4 * r + c] = m(r, c);
    }
  }
  if (split.info.world_up && frame.cam_from_world) {
    const Eigen::Vector3d up = frame.cam_from_world->rotation * *split.info.world_up;
    frame_info.cam_up = {up.x(), up.y(), up.z()};
  }
  return frame_info;
}

// Resizes a sparse depth map to W x H validity-aware: each valid sample goes to the pixel it
// falls in and, when several do, the one nearest the pixel centre wins (the others are added to
// `merged`). Returns (column, row, depth_m) triples in row-major order.
std::vector<float> ResizeSparse(const DepthMap& sparse, int w, int h, int64_t* merged) {
  const double sx = static_cast<double>(w) / sparse.width;
  const double sy = static_cast<double>(h) / sparse.height;
  std::vector<float> best_depth(static_cast<size_t>(w) * h, 0.0f);
  std::vector<double> best_distance(static_cast<size_t>(w) * h, 1e30);
  for (int y = 0; y < sparse.height; ++y) {
    for (int x = 0; x < sparse.width; ++x) {
      const float d = sparse.at(x, y);
      if (!(d > 0 && std::isfinite(d))) continue;
      const double u = (x + 0.5) * sx;
      const double v = (y + 0.5) * sy;
      const int tx = std::min(w - 1, static_cast<int>(u));
      const int ty = std::min(h - 1, static_cast<int>(v));
      const double distance = (u - tx - 0.5) * (u - tx - 0.5) + (v - ty - 0.5) * (v - ty - 0.5);
      const size_t t = static_cast<size_t>(ty) * w + tx;
      if (best_depth[t] > 0) ++*merged;
      if (distance < best_distance[t]) {
        best_distance[t] = distance;
        best_depth[t] = d;
      }
    }
  }
  std::vector<float> points;
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      const float d = best_depth[static_cast<size_t>(y) * w + x];
      if (d <= 0) continue;
      points.insert(points.end(), {static_cast<float>(x), static_cast<float>(y), d});
    }
  }
  return points;
}

// Resizes an instance mask to W x H (nearest) and renumbers its instances 1..K in ascending
// order of their ids; throws dnd::Error naming `where` for more than 255 instances.
cv::Mat ResizeMask(InstanceMask mask, int w, int h, const std::string& where) {
  cv::Mat resized;
  cv::resize(AsCvMat(mask), resized, cv::Size(w, h), 0, 0, cv::INTER_NEAREST);
  std::set<uint16_t> ids;
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      if (resized.at<uint16_t>(y, x) != 0) ids.insert(resized.at<uint16_t>(y, x));
    }
  }
  Check(ids.size() <= 255, where, " has ", ids.size(),
        " person instances at the pack size; a pack holds at most 255");
  std::map<uint16_t, uint8_t> renumber;
  for (uint16_t id : ids) renumber[id] = static_cast<uint8_t>(renumber.size() + 1);
  cv::Mat out = cv::Mat::zeros(h, w, CV_8UC1);
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      const uint16_t id = resized.at<uint16_t>(y, x);
      if (id != 0) out.at<uint8_t>(y, x) = renumber.at(id);
    }
  }
  return out;
}

// One pack frame after resizing.
struct PackedFrame {
  cv::Mat rgb;                // CV_8UC3 RGB, width x height
  cv::Mat mask;               // CV_8UC1 renumbered instances
  std::vector<float> points;  // (col, row, depth) triples
};

// Reads one split frame and resizes its image, sparse input and mask to the pack resolution;
// counts frames without sparse input or mask, and merged samples, into `summary`.
PackedFrame ReadPackedFrame(const Split& split, const FrameRecord& frame,
                            const PackOptions& options, const DepthEncoding& sparse_encoding,
                            PackSummary* summary) {
  const int w = options.width;
  const int h = options.height;
  PackedFrame packed;
  const RgbImage rgb = ReadRgb(split.Resolve(frame.rgb));
  Check(rgb.width == frame.camera.width && rgb.height == frame.camera.height, frame.rgb,
        ": frame ", frame.id, " image is ", rgb.width, "x", rgb.height, ", its camera ",
        frame.camera.width, "x", frame.camera.height);
  packed.rgb = ResizeRgb(rgb, w, h);
  const std::string sparse_path = options.sparse_variant.empty()
                                      ? frame.sparse
                                      : (frame.sparse_variants.count(options.sparse_variant) > 0
                                             ? frame.sparse_variants.at(options.sparse_variant)
                                             : std::string());
  if (sparse_path.empty()) {
    ++summary->frames_without_sparse;
  } else {
    const DepthMap sparse = ReadDepth(split.Resolve(sparse_path), sparse_encoding,
                                      frame.camera.width, frame.camera.height);
    packed.points = ResizeSparse(sparse, w, h, &summary->sparse_points_merged);
    summary->sparse_points += static_cast<int64_t>(packed.points.size() / 3);
  }
  if (frame.mask.empty()) {
    ++summary->frames_without_mask;
    packed.mask = cv::Mat::zeros(h, w, CV_8UC1);
  } else {
    InstanceMask mask = ReadInstanceMask(split.Resolve(frame.mask));
    Check(mask.width == frame.camera.width && mask.height == frame.camera.height, frame.mask,
          ": frame ", frame.id, " mask is ", mask.width, "x", mask.height, ", its camera ",
          frame.camera.width, "x", frame.camera.height);
    packed.mask = ResizeMask(std::move(mask), w, h, StrCat(frame.mask, ": frame ", frame.id));
  }
  return packed;
}

// Fills `flow` (2 x H x W x 2 floats, zeros where a neighbour is missing) with the flow of
// centre `p` to its neighbours: imported from .flo files or computed with DIS.
void ComputeCentreFlow(const Split& split, const PackPlan& plan, int64_t p,
                       const PackOptions& options, const cv::Mat& centre_rgb,
                       cv::DISOpticalFlow* dis, std::vector<float>* flow, PackSummary* summary) {
  const int w = options.width;
  const int h = options.height;
  const bool import_flow = !options.flow_dir.empty();
  std::fill(flow->begin(), flow->end(), 0.0f);
  cv::Mat grey_t;
  if (!import_flow) cv::cvtColor(centre_rgb, grey_t, cv::COLOR_RGB2GRAY);
  for (int s = 0; s < 2; ++s) {
    const int64_t neighbour = plan.centre_neighbours[static_cast<size_t>(p)][s];
    if (neighbour < 0) continue;
    const FrameRecord& other = split.frames[static_cast<size_t>(neighbour)];
    cv::Mat field;
    if (import_flow) {
      field = ImportFlo(fs::path(options.flow_dir) /
                            PackFloFileName(split.frames[plan.centres[static_cast<size_t>(p)]].id,
                                            other.id),
                        w, h, &summary->flo_unknown_vectors);
      ++summary->flo_files;
    } else {
      const cv::Mat other_rgb = ResizeRgb(ReadRgb(split.Resolve(other.rgb)), w, h);
      cv::Mat grey_tp;
      cv::cvtColor(other_rgb, grey_tp, cv::COLOR_RGB2GRAY);
      dis->calc(grey_t, grey_tp, field);  // I_t(p) ~ I_t'(p + flow)
    }
    for (int y = 0; y < h; ++y) {
      std::memcpy(flow->data() + (static_cast<size_t>(s) * h + y) * w * 2,
                  field.ptr<cv::Vec2f>(y), static_cast<size_t>(w) * 2 * sizeof(float));
    }
  }
}

// The provenance of a pack: options, OpenCV's version and notes on flow and refusals.
Provenance PackProvenance(const PackOptions& options, const std::string& split_hash,
                          const PackManifest& manifest, const PackSummary& summary) {
  Provenance provenance = Provenance::ForCurrentProcess();
  provenance.AddInputHash("split", options.split_dir, split_hash);
  provenance.versions["opencv"] = CV_VERSION;
  provenance.options["size"] = StrCat(options.width, "x", options.height);
  provenance.options["partition"] = options.partition;
  provenance.options["sparse_variant"] = options.sparse_variant;
  provenance.options["max_frames"] = std::to_string(options.max_frames);
  if (!options.flow_dir.empty()) {
    provenance.options["flow_dir"] = options.flow_dir;
    provenance.notes.push_back(StrCat("optical flow: imported from ", summary.flo_files,
                                      " Middlebury .flo files in ", options.flow_dir, " (",
                                      summary.flo_unknown_vectors, " unknown vectors set to 0)"));
  }
  if (manifest.flow_method == "dis_medium") {
    provenance.notes.push_back(
        "optical flow: OpenCV DIS (PRESET_MEDIUM) instead of the paper's FlowNet2 (deviation)");
  }
  provenance.notes.push_back(
      StrCat("neighbours refused (test-derived): ", summary.neighbours_refused_test,
             ", without pose: ", summary.neighbours_without_pose));
  return provenance;
}

}  // namespace

std::string PackFloFileName(const std::string& centre_id, const std::string& neighbour_id) {
  return centre_id + "_to_" + neighbour_id + ".flo";
}

void PackOptions::Check() const {
  dnd::Check(!split_dir.empty(), "--split is required");
  dnd::Check(!out_dir.empty(), "--out is required");
  dnd::Check(width >= 64 && height >= 64 && width % 32 == 0 && height % 32 == 0,
             "--size must be WxH with multiples of 32, at least 64 (e.g. 256x192), got ", width,
             "x", height);
  dnd::Check(partition == "train" || partition == "test",
             "--partition must be train or test, got '", partition, "'");
  dnd::Check(frames_per_shard >= 1, "--frames-per-shard must be >= 1");
  dnd::Check(max_frames == -1 || max_frames >= 1, "--limit-frames must be >= 1 (or -1 for all)");
  if (!flow_dir.empty()) {
    dnd::Check(flow, "--flow-dir and --no-flow exclude each other");
    dnd::Check(partition == "train",
               "--flow-dir applies to training packs only (a test pack holds no flow)");
  }
}

PackSummary WritePack(const PackOptions& options) {
  options.Check();
  const Split split = ReadSplit(options.split_dir);
  CheckUniqueFrameIds(split);
  const std::string split_hash = SplitHash(options.split_dir);
  const SplitInfo& info = split.info;
  if (!options.sparse_variant.empty()) {
    Check(info.sparse_variants.count(options.sparse_variant) > 0, options.split_dir,
          "/split.json: no sparse variant '", options.sparse_variant, "'");
  }
  PackSummary summary;
  const PackPlan plan = PlanPack(split, options, &summary);
  summary.centres = static_cast<int64_t>(plan.centres.size());
  summary.context_frames = static_cast<int64_t>(plan.pack_frames.size() - plan.centres.size());
  const int64_t n = static_cast<int64_t>(plan.pack_frames.size());
  const int w = options.width;
  const int h = options.height;
  PackManifest manifest = MakeManifest(split, split_hash, options, plan);
  if (!options.flow_dir.empty()) CheckFloFiles(split, plan, options, summary);
  const std::string sparse_key = options.sparse_variant.empty() ? "sparse" : options.sparse_variant;
  DepthEncoding sparse_encoding;
  sparse_encoding.format = "auto";
  if (info.encodings.count(sparse_key) > 0) sparse_encoding = info.encodings.at(sparse_key);

  // Write into a temporary sibling folder, renamed at the end.
  const fs::path out(options.out_dir);
  if (fs::exists(out)) {
    Check(fs::exists(out / kPackManifestFileName) || fs::is_empty(out), out.string(),
          ": exists and is not a pack; refusing to overwrite");
  }
  if (out.has_parent_path()) CreateDirectories(out.parent_path());
  // One `dnd pack` per output at a time; under its lock, what killed runs left is removed.
  const UnitLock lock(out.string() + ".lock", "the pack " + out.string());
  const int stale_temporaries = RemoveStaleTemporaries(out);
  if (lock.took_over_stale() || stale_temporaries > 0) {
    std::printf("%s: took over a stale lock, removed %d temporary folders of killed runs\n",
                out.c_str(), stale_temporaries);
  }
  const fs::path temporary = TemporarySiblingPath(out);
  CreateDirectories(temporary);
  cv::Ptr<cv::DISOpticalFlow> dis = cv::DISOpticalFlow::create(cv::DISOpticalFlow::PRESET_MEDIUM);
  Progress progress(StrCat("pack ", options.partition, " frames"), n);
  try {
    PackShardWriter writer(temporary, w, h, n, options.frames_per_shard);
    for (int64_t p = 0; p < n; ++p) writer.SetFrameInfo(p, MakeFrameInfo(split, plan, p, w, h));
    std::vector<float> flow(static_cast<size_t>(2 * h * w * 2));
    for (int64_t p = 0; p < n; ++p) {
      const PackedFrame packed =
          ReadPackedFrame(split, split.frames[plan.pack_frames[static_cast<size_t>(p)]], options,
                          sparse_encoding, &summary);
      PackFrameArrays arrays;
      arrays.rgb = packed.rgb.data;
      arrays.mask = packed.mask.data;
      arrays.sparse_points = &packed.points;
      if (manifest.flow_method != "none" && p < summary.centres) {
        ComputeCentreFlow(split, plan, p, options, packed.rgb, dis.get(), &flow, &summary);
        arrays.flow = flow.data();
      }
      writer.AddFrame(arrays);
      progress.Advance();
    }
    progress.Finish();
    manifest.sparse_depth_m = writer.Finish();
    summary.sparse_depth_m = *manifest.sparse_depth_m;
    summary.depth_valid_range_m = info.gt_valid_range_m;
    PackProvenance(options, split_hash, manifest, summary).WriteToDirectory(temporary);
    WriteFileAtomic(temporary / kPackManifestFileName, PackManifestToJson(manifest));
    if (fs::exists(out)) fs::remove_all(out);
    fs::rename(temporary, out);
  } catch (...) {
    std::error_code ignored;
    fs::remove_all(temporary, ignored);
    throw;
  }
  return summary;
}

}  // namespace dnd
