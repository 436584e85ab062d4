// The context of a kapture ingest: what every stage derives from the capture and the options
// (sensors, cameras, candidate frames and their processing order, the ground-truth source,
// the undistorters), and small helpers the stages share. Internal to ingest/kapture/.
#pragma once

#include <chrono>
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <map>
#include <memory>
#include <set>
#include <string>
#include <vector>

#include "core/camera.h"
#include "core/split.h"
#include "ingest/kapture/ground_truth_source.h"
#include "ingest/kapture/kapture_ingest_options.h"
#include "ingest/kapture/kapture_reader.h"
#include "ingest/kapture/undistortion.h"
#include "ingest/masks/coco_masks.h"

namespace dnd::kapture {

// One selected camera record.
struct Candidate {
  const KaptureRecord* record = nullptr;
  std::string sensor_id;
  int64_t index = 0;
  std::string id;
};

// Everything every stage derives from the capture and the options. Not movable: the poses and
// the ground-truth source keep references into it.
struct IngestContext {
  explicit IngestContext(const KaptureIngestOptions& options_in);
  IngestContext(const IngestContext&) = delete;
  IngestContext& operator=(const IngestContext&) = delete;

  Partition PartitionOf(const Candidate& c) const;

  KaptureIngestOptions options;
  KaptureCapture capture;
  TimestampUnit unit;
  bool timed;
  std::unique_ptr<KapturePoses> poses;
  std::vector<std::string> sensors;
  std::map<std::string, Camera> raw_cameras, target_cameras;
  std::map<std::string, int> camera_index;
  std::vector<Camera> colmap_cameras;
  std::vector<Candidate> candidates;
  // Processing order: positions -> candidate index (time order across sensors).
  std::vector<size_t> order;
  std::set<std::string> test_names;
  // The image times of --test-every.
  std::set<int64_t> test_times;
  GroundTruthSourceOptions gt_options;
  std::string gt_source;
  std::unique_ptr<GroundTruthSource> ground_truth;
  DepthEncoding encoding;
  std::string depth_ext;
  std::map<std::string, std::unique_ptr<Undistorter>> undistorters;
  std::string mask_source;
  // Masks from a COCO instance JSON (--masks FILE.json), else null.
  std::unique_ptr<const CocoMasks> coco_masks;
  std::vector<std::string> notes;
};

// Returns `path` relative to `base` when it lies inside it, else absolute and normalized.
std::string RelativeOrAbsolute(const std::filesystem::path& path,
                               const std::filesystem::path& base);

// Runs body(0 .. count-1) on `threads` threads (util/parallel_for.h) with a progress bar
// `label`; rethrows the first exception, with its type, after the threads stopped.
void RunParallel(size_t count, int threads, const std::function<void(size_t)>& body,
                 const std::string& label);

// Returns the seconds elapsed since `start`.
double SecondsSince(std::chrono::steady_clock::time_point start);

// Creates the output subfolders of frames.
void CreateFrameFolders(const std::filesystem::path& out);

// Returns the output subfolders of frames (rgb, mask, gt, gt_confidence, gt_reason, sparse).
std::vector<std::filesystem::path> FrameFolders(const std::filesystem::path& out);

// Removes from `dirs` the temporary files ("<id>.tmp-PID-T-N<ext>") that a killed run left for
// the frames at positions [begin, end) of ctx.order; call it holding the lock of the unit that
// writes those frames. Returns how many were removed.
int RemoveFrameTemporaries(const IngestContext& ctx, const std::vector<std::filesystem::path>& dirs,
                           int64_t begin, int64_t end);

}  // namespace dnd::kapture
