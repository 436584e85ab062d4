#include "ingest/pack/pack_writer.h"

#include <opencv2/imgproc.hpp>
#include <opencv2/video/tracking.hpp>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <map>
#include <set>

#include "core/image.h"
#include "core/split.h"
#include "core_io/depth_io.h"
#include "core_io/image_io.h"
#include "ingest/pack/flo_io.h"
#include "model/pack_format.h"
#include "util/error.h"
#include "util/file_util.h"
#include "util/npy.h"
#include "util/progress.h"
#include "util/provenance.h"

namespace dnd {
namespace {

namespace fs = std::filesystem;

bool IsTrainDerived(const FrameRecord& frame) {
  return frame.partition == Partition::kTrain ||
         (frame.partition == Partition::kContext && frame.context_of == Partition::kTrain);
}

// One pack frame after resizing.
struct PackedFrame {
  cv::Mat rgb;                // CV_8UC3 RGB, width x height
  cv::Mat mask;               // CV_8UC1 renumbered instances
  std::vector<float> points;  // (col, row, depth) triples
  std::array<double, 4> intrinsics{};
};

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
  const std::string split_hash = SplitHash(options.split_dir);
  const SplitInfo& info = split.info;
  if (!options.sparse_variant.empty()) {
    Check(info.sparse_variants.count(options.sparse_variant) > 0, options.split_dir,
          "/split.json: no sparse variant '", options.sparse_variant, "'");
  }
  const bool train = options.partition == "train";
  const Partition wanted = train ? Partition::kTrain : Partition::kTest;
  PackSummary summary;

  // Centres, evenly spaced when limited.
  std::vector<size_t> all_centres;
  for (size_t i = 0; i < split.frames.size(); ++i) {
    if (split.frames[i].partition == wanted) all_centres.push_back(i);
  }
  Check(!all_centres.empty(), options.split_dir, ": no ", options.partition, " frames to pack");
  std::vector<size_t> centres = all_centres;
  if (options.max_frames > 0 && static_cast<int64_t>(all_centres.size()) > options.max_frames) {
    centres.clear();
    for (int64_t k = 0; k < options.max_frames; ++k) {
      centres.push_back(all_centres[static_cast<size_t>(
          k * static_cast<int64_t>(all_centres.size()) / options.max_frames)]);
    }
  }

  // Pack frames: the centres, then the context neighbours they need.
  std::vector<size_t> pack_frames = centres;
  std::map<size_t, int32_t> pack_index;
  for (size_t k = 0; k < centres.size(); ++k) pack_index[centres[k]] = static_cast<int32_t>(k);
  std::vector<std::array<int64_t, 2>> centre_neighbours(centres.size(), {-1, -1});
  if (train) {
    for (size_t k = 0; k < centres.size(); ++k) {
      const FrameRecord& frame = split.frames[centres[k]];
      const std::array<int64_t, 2> nb = split.Neighbors(centres[k]);
      for (int s = 0; s < 2; ++s) {
        if (nb[s] < 0) continue;
        const FrameRecord& other = split.frames[static_cast<size_t>(nb[s])];
        if (!IsTrainDerived(other)) {
          ++summary.neighbours_refused_test;
          continue;
        }
        if (!frame.cam_from_world || !other.cam_from_world) {
          ++summary.neighbours_without_pose;
          continue;
        }
        centre_neighbours[k][s] = nb[s];
        if (pack_index.count(static_cast<size_t>(nb[s])) == 0) {
          pack_index[static_cast<size_t>(nb[s])] = static_cast<int32_t>(pack_frames.size());
          pack_frames.push_back(static_cast<size_t>(nb[s]));
        }
        ++summary.neighbours_used;
      }
    }
  }
  summary.centres = static_cast<int64_t>(centres.size());
  summary.context_frames = static_cast<int64_t>(pack_frames.size() - centres.size());
  const int64_t n = static_cast<int64_t>(pack_frames.size());
  const int w = options.width;
  const int h = options.height;

  PackManifest manifest;
  manifest.partition = options.partition;
  manifest.width = w;
  manifest.height = h;
  manifest.dataset = info.dataset;
  manifest.split_dir = options.split_dir;
  manifest.split_sha256 = split_hash;
  manifest.sparse_variant = options.sparse_variant;
  manifest.sparse_scale = options.sparse_variant.empty()
                              ? info.sparse_scale
                              : info.sparse_variants.at(options.sparse_variant).scale;
  manifest.mask_kind = info.mask_kind;
  manifest.mask_source = info.mask_source;
  const bool import_flow = !options.flow_dir.empty();
  manifest.flow_method =
      !train || !options.flow ? "none" : (import_flow ? "flo_import" : "dis_medium");
  if (import_flow) {
    // Every .flo file the pack needs, checked before anything is read or written.
    Check(fs::is_directory(options.flow_dir), "--flow-dir ", options.flow_dir, ": no such folder");
    int64_t missing = 0;
    std::string first_missing;
    for (size_t k = 0; k < centres.size(); ++k) {
      for (int s = 0; s < 2; ++s) {
        if (centre_neighbours[k][s] < 0) continue;
        const fs::path path =
            fs::path(options.flow_dir) /
            PackFloFileName(split.frames[centres[k]].id,
                            split.frames[static_cast<size_t>(centre_neighbours[k][s])].id);
        if (fs::is_regular_file(path)) continue;
        if (missing++ == 0) first_missing = path.string();
      }
    }
    Check(missing == 0, first_missing, ": no such .flo file (--flow-dir needs ",
          "<centre id>_to_<neighbour id>.flo for every centre and neighbour used; ", missing,
          " of ", summary.neighbours_used, " missing)");
  }
  if (info.world_up) {
    manifest.world_up =
        std::array<double, 3>{info.world_up->x(), info.world_up->y(), info.world_up->z()};
  }
  manifest.depth_valid_range_m = info.gt_valid_range_m;
  manifest.frames_per_shard = options.frames_per_shard;
  manifest.centre_count = summary.centres;
  for (size_t i : pack_frames) manifest.frame_ids.push_back(split.frames[i].id);

  NpyArray is_centre = MakeNpyArray(NpyDtype::kUint8, {n});
  NpyArray intrinsics = MakeNpyArray(NpyDtype::kFloat64, {n, 4});
  NpyArray source_size = MakeNpyArray(NpyDtype::kInt32, {n, 2});
  NpyArray neighbors = MakeNpyArray(NpyDtype::kInt32, {n, 2});
  NpyArray tp_from_t = MakeNpyArray(NpyDtype::kFloat64, {n, 2, 4, 4});
  NpyArray cam_up = MakeNpyArray(NpyDtype::kFloat64, {n, 3});
  std::fill(neighbors.MutableAs<int32_t>(), neighbors.MutableAs<int32_t>() + 2 * n, -1);
  for (int64_t p = 0; p < n; ++p) {
    const FrameRecord& frame = split.frames[pack_frames[p]];
    is_centre.MutableAs<uint8_t>()[p] = p < summary.centres ? 1 : 0;
    source_size.MutableAs<int32_t>()[2 * p] = frame.camera.width;
    source_size.MutableAs<int32_t>()[2 * p + 1] = frame.camera.height;
    const Camera camera = frame.camera.PinholePart().Rescaled(w, h);
    double* k = intrinsics.MutableAs<double>() + 4 * p;
    k[0] = camera.FocalX();
    k[1] = camera.FocalY();
    k[2] = camera.PrincipalX();
    k[3] = camera.PrincipalY();
    for (int s = 0; s < 2; ++s) {
      double* pose = tp_from_t.MutableAs<double>() + (p * 2 + s) * 16;
      for (int d = 0; d < 4; ++d) pose[5 * d] = 1.0;
      if (p >= summary.centres || centre_neighbours[p][s] < 0) continue;
      const FrameRecord& other = split.frames[static_cast<size_t>(centre_neighbours[p][s])];
      neighbors.MutableAs<int32_t>()[2 * p + s] =
          pack_index.at(static_cast<size_t>(centre_neighbours[p][s]));
      const Eigen::Matrix<double, 3, 4> m =
          RelativePose(*frame.cam_from_world, *other.cam_from_world).ToMatrix3x4();
      for (int r = 0; r < 3; ++r) {
        for (int c = 0; c < 4; ++c) pose[4 * r + c] = m(r, c);
      }
    }
    if (info.world_up && frame.cam_from_world) {
      const Eigen::Vector3d up = frame.cam_from_world->rotation * *info.world_up;
      for (int d = 0; d < 3; ++d) cam_up.MutableAs<double>()[3 * p + d] = up[d];
    }
  }

  // Write into a temporary sibling folder, renamed at the end.
  const fs::path out(options.out_dir);
  if (fs::exists(out)) {
    Check(fs::exists(out / kPackManifestFileName) || fs::is_empty(out), out.string(),
          ": exists and is not a pack; refusing to overwrite");
  }
  if (out.has_parent_path()) CreateDirectories(out.parent_path());
  const fs::path temporary = TemporarySiblingPath(out);
  CreateDirectories(temporary);
  const std::string sparse_key = options.sparse_variant.empty() ? "sparse" : options.sparse_variant;
  DepthEncoding sparse_encoding;
  sparse_encoding.format = "auto";
  if (info.encodings.count(sparse_key) > 0) sparse_encoding = info.encodings.at(sparse_key);

  cv::Ptr<cv::DISOpticalFlow> dis = cv::DISOpticalFlow::create(cv::DISOpticalFlow::PRESET_MEDIUM);
  auto process = [&](size_t split_index) {
    const FrameRecord& frame = split.frames[split_index];
    PackedFrame packed;
    const RgbImage rgb = ReadRgb(split.Resolve(frame.rgb));
    Check(rgb.width == frame.camera.width && rgb.height == frame.camera.height, frame.rgb,
          ": frame ", frame.id, " image is ", rgb.width, "x", rgb.height, ", its camera ",
          frame.camera.width, "x", frame.camera.height);
    packed.rgb = ResizeRgb(rgb, w, h);
    // Sparse input, validity-aware: nearest valid sample per target pixel.
    const std::string sparse_path = options.sparse_variant.empty()
                                        ? frame.sparse
                                        : (frame.sparse_variants.count(options.sparse_variant) > 0
                                               ? frame.sparse_variants.at(options.sparse_variant)
                                               : std::string());
    if (sparse_path.empty()) {
      ++summary.frames_without_sparse;
    } else {
      const DepthMap sparse = ReadDepth(split.Resolve(sparse_path), sparse_encoding,
                                        frame.camera.width, frame.camera.height);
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
          if (best_depth[t] > 0) ++summary.sparse_points_merged;
          if (distance < best_distance[t]) {
            best_distance[t] = distance;
            best_depth[t] = d;
          }
        }
      }
      for (int y = 0; y < h; ++y) {
        for (int x = 0; x < w; ++x) {
          const float d = best_depth[static_cast<size_t>(y) * w + x];
          if (d <= 0) continue;
          packed.points.insert(packed.points.end(),
                               {static_cast<float>(x), static_cast<float>(y), d});
        }
      }
      summary.sparse_points += static_cast<int64_t>(packed.points.size() / 3);
    }
    packed.mask = cv::Mat::zeros(h, w, CV_8UC1);
    if (frame.mask.empty()) {
      ++summary.frames_without_mask;
    } else {
      InstanceMask mask = ReadInstanceMask(split.Resolve(frame.mask));
      cv::Mat resized;
      cv::resize(AsCvMat(mask), resized, cv::Size(w, h), 0, 0, cv::INTER_NEAREST);
      std::set<uint16_t> ids;
      for (int y = 0; y < h; ++y) {
        for (int x = 0; x < w; ++x) {
          if (resized.at<uint16_t>(y, x) != 0) ids.insert(resized.at<uint16_t>(y, x));
        }
      }
      Check(ids.size() <= 255, frame.mask, ": frame ", frame.id, " has ", ids.size(),
            " person instances at the pack size; a pack holds at most 255");
      std::map<uint16_t, uint8_t> renumber;
      for (uint16_t id : ids) renumber[id] = static_cast<uint8_t>(renumber.size() + 1);
      for (int y = 0; y < h; ++y) {
        for (int x = 0; x < w; ++x) {
          const uint16_t id = resized.at<uint16_t>(y, x);
          if (id != 0) packed.mask.at<uint8_t>(y, x) = renumber.at(id);
        }
      }
    }
    return packed;
  };

  Progress progress(StrCat("pack ", options.partition, " frames"), n);
  std::vector<float> sparse_depths_m;  // every packed point's depth, for the manifest
  try {
    for (int64_t shard = 0; shard < manifest.NumShards(); ++shard) {
      const int64_t first = shard * options.frames_per_shard;
      const int64_t count = std::min(options.frames_per_shard, n - first);
      NpyArray rgb = MakeNpyArray(NpyDtype::kUint8, {count, h, w, 3});
      NpyArray mask = MakeNpyArray(NpyDtype::kUint8, {count, h, w});
      NpyArray flow = MakeNpyArray(NpyDtype::kFloat16, {count, 2, h, w, 2});
      NpyArray offsets = MakeNpyArray(NpyDtype::kInt64, {count + 1});
      std::vector<float> points;
      for (int64_t c = 0; c < count; ++c) {
        const int64_t p = first + c;
        const PackedFrame packed = process(pack_frames[p]);
        std::memcpy(rgb.MutableAs<uint8_t>() + c * h * w * 3, packed.rgb.data,
                    static_cast<size_t>(h) * w * 3);
        std::memcpy(mask.MutableAs<uint8_t>() + c * h * w, packed.mask.data,
                    static_cast<size_t>(h) * w);
        points.insert(points.end(), packed.points.begin(), packed.points.end());
        for (size_t k = 2; k < packed.points.size(); k += 3) {
          sparse_depths_m.push_back(packed.points[k]);
        }
        offsets.MutableAs<int64_t>()[c + 1] = static_cast<int64_t>(points.size() / 3);
        if (manifest.flow_method != "none" && p < summary.centres) {
          cv::Mat grey_t;
          if (!import_flow) cv::cvtColor(packed.rgb, grey_t, cv::COLOR_RGB2GRAY);
          for (int s = 0; s < 2; ++s) {
            if (centre_neighbours[p][s] < 0) continue;
            const FrameRecord& other = split.frames[static_cast<size_t>(centre_neighbours[p][s])];
            cv::Mat field;
            if (import_flow) {
              field = ImportFlo(fs::path(options.flow_dir) /
                                    PackFloFileName(split.frames[pack_frames[p]].id, other.id),
                                w, h, &summary.flo_unknown_vectors);
              ++summary.flo_files;
            } else {
              const cv::Mat other_rgb = ResizeRgb(ReadRgb(split.Resolve(other.rgb)), w, h);
              cv::Mat grey_tp;
              cv::cvtColor(other_rgb, grey_tp, cv::COLOR_RGB2GRAY);
              dis->calc(grey_t, grey_tp, field);  // I_t(p) ~ I_t'(p + flow)
            }
            uint16_t* dst = flow.MutableAs<uint16_t>() + (c * 2 + s) * h * w * 2;
            for (int y = 0; y < h; ++y) {
              const cv::Vec2f* row = field.ptr<cv::Vec2f>(y);
              for (int x = 0; x < w; ++x) {
                dst[(static_cast<int64_t>(y) * w + x) * 2] = FloatToHalf(row[x][0]);
                dst[(static_cast<int64_t>(y) * w + x) * 2 + 1] = FloatToHalf(row[x][1]);
              }
            }
          }
        }
        progress.Advance();
      }
      NpyArray sparse_points =
          MakeNpyArray(NpyDtype::kFloat32, {static_cast<int64_t>(points.size() / 3), 3});
      std::copy(points.begin(), points.end(), sparse_points.MutableAs<float>());
      WriteNpy(temporary / PackShardFileName("rgb", shard), rgb);
      WriteNpy(temporary / PackShardFileName("mask", shard), mask);
      WriteNpy(temporary / PackShardFileName("flow", shard), flow);
      WriteNpy(temporary / PackShardFileName("sparse_offsets", shard), offsets);
      WriteNpy(temporary / PackShardFileName("sparse_points", shard), sparse_points);
    }
    progress.Finish();
    WriteNpy(temporary / "is_centre.npy", is_centre);
    WriteNpy(temporary / "intrinsics.npy", intrinsics);
    WriteNpy(temporary / "source_size.npy", source_size);
    WriteNpy(temporary / "neighbors.npy", neighbors);
    WriteNpy(temporary / "tp_from_t.npy", tp_from_t);
    WriteNpy(temporary / "cam_up.npy", cam_up);
    Provenance provenance = Provenance::ForCurrentProcess();
    provenance.AddInputHash("split", options.split_dir, split_hash);
    provenance.versions["opencv"] = CV_VERSION;
    provenance.options["size"] = StrCat(w, "x", h);
    provenance.options["partition"] = options.partition;
    provenance.options["sparse_variant"] = options.sparse_variant;
    provenance.options["max_frames"] = std::to_string(options.max_frames);
    if (import_flow) {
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
    provenance.WriteToDirectory(temporary);
    manifest.sparse_depth_m = ComputeSparseDepthStats(std::move(sparse_depths_m));
    summary.sparse_depth_m = *manifest.sparse_depth_m;
    summary.depth_valid_range_m = info.gt_valid_range_m;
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
