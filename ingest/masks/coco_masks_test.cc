// Tests of the COCO instance JSON reader: compressed and uncompressed RLE, polygons, person
// categories, scores, file-name matching and one-line errors.
#include "ingest/masks/coco_masks.h"

#include <gtest/gtest.h>

#include <filesystem>

#include "util/error.h"
#include "util/file_util.h"

namespace dnd {
namespace {

namespace fs = std::filesystem;

// pycocotools' rleToString, written from its description, to build test strings.
std::string EncodeCounts(const std::vector<int64_t>& counts) {
  std::string s;
  for (size_t i = 0; i < counts.size(); ++i) {
    int64_t x = counts[i];
    if (i > 2) x -= counts[i - 2];
    bool more = true;
    while (more) {
      int64_t c = x & 0x1f;
      x >>= 5;
      more = (c & 0x10) ? x != -1 : x != 0;
      if (more) c |= 0x20;
      s.push_back(static_cast<char>(c + 48));
    }
  }
  return s;
}

TEST(CocoMasks, CompressedCountsRoundTrip) {
  const std::vector<int64_t> runs = {0, 5, 3, 1000, 2, 70000, 1, 1, 40};
  const std::vector<uint32_t> decoded = DecodeCocoRleCounts(EncodeCounts(runs));
  ASSERT_EQ(decoded.size(), runs.size());
  for (size_t i = 0; i < runs.size(); ++i) EXPECT_EQ(decoded[i], runs[i]) << i;
  EXPECT_THROW(DecodeCocoRleCounts("\x01"), Error);
}

TEST(CocoMasks, RleAndPolygonsOfPersonsByFileName) {
  const fs::path dir = fs::temp_directory_path() / "dnd_coco_masks_test";
  fs::remove_all(dir);
  CreateDirectories(dir);
  // 4 x 3 image; RLE column-major: column 0 background, column 1 rows 1-2 person.
  const std::string rle = EncodeCounts({4, 2, 6});
  WriteFileAtomic(dir / "a.json", R"({
    "images": [{"id": 7, "file_name": "cam0/100.png", "width": 4, "height": 3},
               {"id": 8, "file_name": "other/200.png", "width": 4, "height": 3}],
    "categories": [{"id": 3, "name": "person"}, {"id": 5, "name": "car"}],
    "annotations": [
      {"image_id": 7, "category_id": 3, "segmentation": {"size": [3, 4], "counts": ")" + rle +
                                                    R"("}},
      {"image_id": 7, "category_id": 5, "segmentation": {"size": [3, 4], "counts": [0, 12]}},
      {"image_id": 7, "category_id": 3, "score": 0.2,
       "segmentation": {"size": [3, 4], "counts": [0, 12]}},
      {"image_id": 8, "category_id": 3, "segmentation": [[2, 0, 3, 0, 3, 2, 2, 2]]},
      {"image_id": 8, "category_id": 3, "segmentation": {"size": [3, 4], "counts": [11, 1]}}]})");
  const CocoMasks masks = CocoMasks::Read(dir / "a.json");
  EXPECT_EQ(masks.num_images(), 2u);
  EXPECT_EQ(masks.num_annotations(), 3u);  // the car and the low score are skipped
  const std::optional<InstanceMask> a = masks.ForImage("cam0/100.png", 4, 3);
  ASSERT_TRUE(a.has_value());
  for (int y = 0; y < 3; ++y) {
    for (int x = 0; x < 4; ++x) {
      EXPECT_EQ(a->at(x, y), (x == 1 && y >= 1) ? 1 : 0) << x << "," << y;
    }
  }
  // Matched by the last component of the path; the polygon covers columns 2-3, rows 0-2; the
  // second instance (last pixel in column-major order) is (3, 2).
  const std::optional<InstanceMask> b = masks.ForImage("records/200.png", 4, 3);
  ASSERT_TRUE(b.has_value());
  EXPECT_EQ(b->at(0, 0), 0);
  EXPECT_EQ(b->at(2, 1), 1);
  EXPECT_EQ(b->at(3, 2), 2);
  EXPECT_FALSE(masks.ForImage("cam0/999.png", 4, 3).has_value());
  EXPECT_THROW(masks.ForImage("cam0/100.png", 8, 6), Error);
  WriteFileAtomic(dir / "bad.json", R"({"images": []})");
  try {
    CocoMasks::Read(dir / "bad.json");
    FAIL() << "expected an error";
  } catch (const Error& error) {
    EXPECT_NE(std::string(error.what()).find("bad.json"), std::string::npos);
  }
  fs::remove_all(dir);
}

}  // namespace
}  // namespace dnd
