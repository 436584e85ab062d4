// Person masks from COCO-style instance JSON, as Detectron2's and MMDetection's dataset
// exports write it (the paper's masks come from Mask R-CNN).
//
// Layout read (https://cocodataset.org/#format-data):
//   images        [{id, file_name, width, height}]
//   annotations   [{image_id, category_id, segmentation, iscrowd?, score?}]
//                 segmentation: polygons [[x0, y0, x1, y1, ...], ...] in pixel coordinates,
//                 or RLE {size: [h, w], counts: "compressed string" | [run lengths]} in
//                 column-major order, runs alternating background / object from background
//   categories    [{id, name}] (optional)
// Persons are the annotations whose category is named "person" (COCO's id 1 when the file has
// no categories). Annotations with a `score` below the threshold are skipped. An image is
// matched by file name: the record's path, or its last component, equals `file_name` or its
// last component. The instances of an image are numbered 1..N in annotation order; a pixel
// covered by several instances keeps the later one.
#pragma once

#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/image.h"

namespace dnd {

// The person instances of every image of one COCO JSON file.
class CocoMasks {
 public:
  // Reads `path`; throws dnd::Error naming the file for invalid JSON or a missing field.
  static CocoMasks Read(const std::filesystem::path& path, double min_score = 0.5);

  // Returns the instance mask of the image matching `image_path` (width x height), or nullopt
  // when the file has no such image. Throws dnd::Error naming the file when the image's size in
  // the file differs or a segmentation is malformed.
  std::optional<InstanceMask> ForImage(const std::string& image_path, int width,
                                       int height) const;

  // Returns the number of images and of person annotations read.
  size_t num_images() const { return images_.size(); }
  size_t num_annotations() const { return num_annotations_; }

 private:
  struct ImageEntry {
    int width = 0, height = 0;
    std::vector<nlohmann::json> segmentations;
  };
  std::filesystem::path path_;
  std::map<std::string, ImageEntry> images_;  // file_name -> entry
  std::map<std::string, std::string> by_base_name_;  // last component -> file_name
  size_t num_annotations_ = 0;
};

// Decodes COCO's compressed RLE counts string (pycocotools' rleFrString) into run lengths.
// Throws dnd::Error when the string is malformed.
std::vector<uint32_t> DecodeCocoRleCounts(const std::string& counts);

}  // namespace dnd
