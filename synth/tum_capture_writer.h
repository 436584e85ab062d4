// The TUM RGB-D half of `dnd synth`: one sequence per camera under DIR/tum (colour, Kinect
// depth 5..20 ms later, rgb.txt, depth.txt, groundtruth.txt, calibration.json) and its oracle
// masks and depth under DIR/oracle/tum (layout in synth/synth.h).
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "synth/kinect.h"
#include "synth/scene.h"
#include "synth/synth.h"
#include "util/provenance.h"

namespace dnd {

// Writes one capture's TUM sequences.
class TumCaptureWriter {
 public:
  // Creates the folders of every camera's sequence and its oracle under `out_dir`.
  TumCaptureWriter(const std::filesystem::path& out_dir, const std::string& preset,
                   const SynthCapturePlan& plan, uint64_t seed);

  // Writes camera `k`'s frame `index` at `us` after t = 0: the colour image, its oracle mask
  // and depth, and the Kinect depth frame rendered 5..20 ms later on `render_threads`. Returns
  // the image path inside the sequence. Thread-safe for distinct `k`; frames of one camera
  // come in time order.
  std::string WriteFrame(size_t k, int64_t index, int64_t us, const SynthScene& scene,
                         const RenderOutput& output, int render_threads);

  // Writes every sequence's rgb.txt, depth.txt, groundtruth.txt, calibration.json and
  // provenance.
  void Finish(const Provenance& provenance) const;

  // The Kinect model of the depth frames.
  const KinectOptions& kinect() const { return kinect_; }

 private:
  std::filesystem::path tum_dir_;
  std::filesystem::path oracle_dir_;
  std::string preset_;
  const SynthCapturePlan& plan_;
  uint64_t seed_ = 0;
  const KinectOptions kinect_;
  std::vector<std::string> rgb_lines_;
  std::vector<std::string> depth_lines_;
};

}  // namespace dnd
