// Readers of the NYU Depth v2 MATLAB files.
//
// nyu_depth_v2_labeled.mat (MATLAB v7.3 = HDF5; read with the HDF5 C API). MATLAB arrays are
// stored transposed (dimensions reversed, column-major becomes row-major):
//   images     uint8   (N, 3, W, H)  MATLAB 480x640x3xN; element (i, c, x, y)
//   depths     float32 (N, W, H)     in-painted depth, metres
//   rawDepths  float32 (N, W, H)     raw Kinect depth projected to the colour camera, 0 = none
//   labels     uint16  (N, W, H)     class per pixel, 0 = unlabelled, k = names{k}
//   instances  uint8   (N, W, H)     instance per pixel within its class (optional here)
//   names      object references (1, C): each to a uint16 (len, 1) MATLAB char array (class names)
// The `person` class is found by its name, never by a fixed id.
//
// splits.mat (MAT v5, zlib-compressed; read with libmatio, which reads v7.3 too):
//   trainNdxs, testNdxs  (K, 1) 1-based indices into the labelled frames (795 and 654).
#pragma once

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "core/image.h"

namespace dnd {

// An open nyu_depth_v2_labeled.mat; frames are read one at a time.
class NyuLabeledFile {
 public:
  // Opens the file and checks that images, depths, rawDepths, labels and names exist with
  // consistent shapes; throws dnd::Error naming the file and the variable otherwise.
  explicit NyuLabeledFile(const std::filesystem::path& path);
  ~NyuLabeledFile();
  NyuLabeledFile(const NyuLabeledFile&) = delete;
  NyuLabeledFile& operator=(const NyuLabeledFile&) = delete;

  // Number of frames, image width and height.
  int64_t size() const { return num_frames_; }
  int width() const { return width_; }
  int height() const { return height_; }
  // Class names (names{1} first).
  const std::vector<std::string>& names() const { return names_; }
  // Returns the 1-based label of class `name`, or -1 when it is not listed.
  int FindClass(const std::string& name) const;
  // True when the file holds `instances`.
  bool has_instances() const { return has_instances_; }

  // Reads frame `i` (0-based) of each variable.
  RgbImage ReadImage(int64_t i) const;
  DepthMap ReadDepth(int64_t i) const;
  DepthMap ReadRawDepth(int64_t i) const;
  Image<uint16_t> ReadLabels(int64_t i) const;
  Image<uint16_t> ReadInstances(int64_t i) const;
  // Returns the mask of class `label`: the frame's `instances` value at pixels of that class
  // (1 when the file has no instances or the value is 0), 0 elsewhere.
  InstanceMask ReadClassMask(int64_t i, int label) const;

 private:
  struct Handles;
  std::filesystem::path path_;
  std::unique_ptr<Handles> handles_;
  int64_t num_frames_ = 0;
  int width_ = 0;
  int height_ = 0;
  bool has_instances_ = false;
  std::vector<std::string> names_;
};

// The official split of the labelled frames (0-based indices).
struct NyuSplits {
  std::vector<int64_t> train;
  std::vector<int64_t> test;
};

// Reads splits.mat (trainNdxs, testNdxs; 1-based in the file); throws dnd::Error naming the file
// when a variable is missing, not numeric, not integral or < 1.
NyuSplits ReadNyuSplits(const std::filesystem::path& path);

}  // namespace dnd
