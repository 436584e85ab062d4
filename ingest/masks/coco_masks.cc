#include "ingest/masks/coco_masks.h"

#include <opencv2/imgproc.hpp>

#include <set>

#include "util/error.h"
#include "util/file_util.h"

namespace dnd {

namespace fs = std::filesystem;

namespace {

std::string BaseName(const std::string& path) {
  const size_t slash = path.find_last_of("/\\");
  return slash == std::string::npos ? path : path.substr(slash + 1);
}

// Paints run lengths (column-major over height x width, background first) as `id`.
void PaintRuns(const std::vector<uint32_t>& runs, int width, int height, uint16_t id,
               const std::string& where, InstanceMask* mask) {
  const uint64_t total = static_cast<uint64_t>(width) * height;
  uint64_t position = 0;
  for (size_t k = 0; k < runs.size(); ++k) {
    const uint64_t end = position + runs[k];
    Check(end <= total, where, ": RLE runs cover more than the ", width, "x", height, " image");
    if (k % 2 == 1) {
      for (uint64_t i = position; i < end; ++i) {
        const int x = static_cast<int>(i / height), y = static_cast<int>(i % height);
        mask->at(x, y) = id;
      }
    }
    position = end;
  }
}

void PaintSegmentation(const nlohmann::json& segmentation, int width, int height, uint16_t id,
                       const std::string& where, InstanceMask* mask) {
  if (segmentation.is_array()) {
    // Polygons in pixel coordinates.
    cv::Mat layer(height, width, CV_8U, cv::Scalar(0));
    std::vector<std::vector<cv::Point>> polygons;
    for (const nlohmann::json& polygon : segmentation) {
      Check(polygon.is_array() && polygon.size() % 2 == 0 && polygon.size() >= 6, where,
            ": a polygon needs an even number (>= 6) of coordinates");
      std::vector<cv::Point> points;
      for (size_t k = 0; k < polygon.size(); k += 2) {
        Check(polygon[k].is_number() && polygon[k + 1].is_number(), where,
              ": polygon coordinates must be numbers");
        points.emplace_back(static_cast<int>(std::lround(polygon[k].get<double>())),
                            static_cast<int>(std::lround(polygon[k + 1].get<double>())));
      }
      polygons.push_back(std::move(points));
    }
    cv::fillPoly(layer, polygons, cv::Scalar(1));
    for (int y = 0; y < height; ++y) {
      for (int x = 0; x < width; ++x) {
        if (layer.at<uint8_t>(y, x) != 0) mask->at(x, y) = id;
      }
    }
    return;
  }
  Check(segmentation.is_object() && segmentation.contains("counts") &&
            segmentation.contains("size"),
        where, ": segmentation must be polygons or RLE {size, counts}");
  const nlohmann::json& size = segmentation["size"];
  Check(size.is_array() && size.size() == 2 && size[0].is_number_integer() &&
            size[1].is_number_integer() && size[0].get<int>() == height &&
            size[1].get<int>() == width,
        where, ": RLE size must be [", height, ", ", width, "]");
  const nlohmann::json& counts = segmentation["counts"];
  std::vector<uint32_t> runs;
  if (counts.is_string()) {
    runs = DecodeCocoRleCounts(counts.get<std::string>());
  } else {
    Check(counts.is_array(), where, ": RLE counts must be a string or a list");
    for (const nlohmann::json& c : counts) {
      Check(c.is_number_integer() && c.get<int64_t>() >= 0, where,
            ": RLE counts must be non-negative integers");
      runs.push_back(static_cast<uint32_t>(c.get<int64_t>()));
    }
  }
  PaintRuns(runs, width, height, id, where, mask);
}

}  // namespace

std::vector<uint32_t> DecodeCocoRleCounts(const std::string& counts) {
  std::vector<int64_t> runs;
  size_t p = 0;
  while (p < counts.size()) {
    int64_t x = 0;
    int k = 0;
    bool more = true;
    while (more) {
      Check(p < counts.size(), "COCO RLE: counts string ends inside a number");
      const int c = static_cast<int>(counts[p]) - 48;
      Check(c >= 0 && c < 64 && k < 12, "COCO RLE: invalid character in counts");
      x |= static_cast<int64_t>(c & 0x1f) << (5 * k);
      more = (c & 0x20) != 0;
      ++p;
      ++k;
      if (!more && (c & 0x10) != 0) x |= -(static_cast<int64_t>(1) << (5 * k));
    }
    if (runs.size() > 2) x += runs[runs.size() - 2];
    Check(x >= 0, "COCO RLE: negative run length");
    runs.push_back(x);
  }
  std::vector<uint32_t> out;
  out.reserve(runs.size());
  for (int64_t r : runs) {
    Check(r <= 0xffffffffLL, "COCO RLE: run length too large");
    out.push_back(static_cast<uint32_t>(r));
  }
  return out;
}

CocoMasks CocoMasks::Read(const fs::path& path, double min_score) {
  CocoMasks masks;
  masks.path_ = path;
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(ReadFileToString(path));
  } catch (const nlohmann::json::exception& error) {
    Fail(path.string(), ": not valid JSON (", error.what(), ")");
  }
  Check(j.is_object() && j.contains("images") && j["images"].is_array() &&
            j.contains("annotations") && j["annotations"].is_array(),
        path.string(), ": expected COCO instance JSON with `images` and `annotations`");
  std::set<int64_t> person_categories;
  if (j.contains("categories") && j["categories"].is_array() && !j["categories"].empty()) {
    for (const nlohmann::json& c : j["categories"]) {
      if (c.is_object() && c.value("name", std::string()) == "person" && c.contains("id") &&
          c["id"].is_number_integer()) {
        person_categories.insert(c["id"].get<int64_t>());
      }
    }
  } else {
    person_categories.insert(1);
  }
  std::map<int64_t, std::string> id_to_name;
  for (size_t i = 0; i < j["images"].size(); ++i) {
    const nlohmann::json& image = j["images"][i];
    const std::string where = path.string() + ": images[" + std::to_string(i) + "]";
    Check(image.is_object() && image.contains("id") && image["id"].is_number_integer() &&
              image.contains("file_name") && image["file_name"].is_string() &&
              image.contains("width") && image["width"].is_number_integer() &&
              image.contains("height") && image["height"].is_number_integer(),
          where, ": needs integer id, width, height and a file_name");
    const std::string name = image["file_name"].get<std::string>();
    ImageEntry& entry = masks.images_[name];
    entry.width = image["width"].get<int>();
    entry.height = image["height"].get<int>();
    id_to_name[image["id"].get<int64_t>()] = name;
    masks.by_base_name_[BaseName(name)] = name;
  }
  for (size_t i = 0; i < j["annotations"].size(); ++i) {
    const nlohmann::json& a = j["annotations"][i];
    const std::string where = path.string() + ": annotations[" + std::to_string(i) + "]";
    Check(a.is_object() && a.contains("image_id") && a["image_id"].is_number_integer() &&
              a.contains("category_id") && a["category_id"].is_number_integer() &&
              a.contains("segmentation"),
          where, ": needs image_id, category_id and segmentation");
    if (person_categories.count(a["category_id"].get<int64_t>()) == 0) continue;
    if (a.contains("score") && a["score"].is_number() && a["score"].get<double>() < min_score) {
      continue;
    }
    const auto name = id_to_name.find(a["image_id"].get<int64_t>());
    Check(name != id_to_name.end(), where, ": image_id ", a["image_id"].get<int64_t>(),
          " is not in images");
    masks.images_[name->second].segmentations.push_back(a["segmentation"]);
    ++masks.num_annotations_;
  }
  return masks;
}

std::optional<InstanceMask> CocoMasks::ForImage(const std::string& image_path, int width,
                                                int height) const {
  auto it = images_.find(image_path);
  if (it == images_.end()) {
    const auto base = by_base_name_.find(BaseName(image_path));
    if (base == by_base_name_.end()) return std::nullopt;
    it = images_.find(base->second);
  }
  const ImageEntry& entry = it->second;
  const std::string where = path_.string() + ": image '" + it->first + "'";
  Check(entry.width == width && entry.height == height, where, " is ", entry.width, "x",
        entry.height, " in the JSON but ", width, "x", height, " on disk");
  InstanceMask mask(width, height, 1, 0);
  Check(entry.segmentations.size() < 65535, where, ": too many instances");
  for (size_t k = 0; k < entry.segmentations.size(); ++k) {
    PaintSegmentation(entry.segmentations[k], width, height, static_cast<uint16_t>(k + 1), where,
                      &mask);
  }
  return mask;
}

}  // namespace dnd
