// Writes one RGB-D frame of a Kinect dataset (TUM RGB-D, NYUv2) into a split: colour, the
// dense depth as ground truth, its SIFT-sparsified samples as the sparse input, and the person
// mask when there is one.
//
// Files: rgb/<id>.png, gt/<id><ext>, sparse/<id><ext>, mask/<id>.png (16-bit instances), with
// <ext> from the depth encoding. The frame's paths and statistics (num_gt, num_sparse,
// num_people, crowd_density) are filled in.
#pragma once

#include <cstddef>
#include <filesystem>
#include <string>

#include "core/image.h"
#include "core/split.h"
#include "ingest/sparsify/sift_sparsify.h"

namespace dnd {

// Inputs of WriteKinectFrame() that are not pixels.
struct KinectFrameOptions {
  SiftSparsifyOptions sift;
  // Encoding of gt and sparse files.
  DepthEncoding depth_encoding;
  // When non-empty and the colour image needs no change, this PNG file is copied byte for byte
  // to rgb/<id>.png instead of re-encoding `rgb`.
  std::filesystem::path rgb_png_to_copy;
};

// Writes the frame's files under `split_dir` and fills `frame` (paths, stats). `mask` may be
// null. The sparse samples are taken from `sparse_from` when given (e.g. NYU's raw depth when
// the ground truth is in-painted), from `gt` otherwise. Throws dnd::Error naming the frame when
// sizes disagree.
void WriteKinectFrame(const std::filesystem::path& split_dir, const RgbImage& rgb,
                      const DepthMap& gt, const InstanceMask* mask,
                      const KinectFrameOptions& options, FrameRecord* frame,
                      SiftSparsifyStats* sift_stats = nullptr,
                      const DepthMap* sparse_from = nullptr);

// Fills num_people and crowd_density of `stats` from a person mask.
void FillMaskStats(const InstanceMask& mask, FrameStats* stats);

}  // namespace dnd
