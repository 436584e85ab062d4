#include "metrics/mask_morphology.h"

#include <gtest/gtest.h>

#include "util/error.h"

namespace dnd {
namespace {

// Sets the pixels of the rectangle [x0, x1] x [y0, y1] (inclusive) to `id`.
void Fill(InstanceMask* mask, int x0, int y0, int x1, int y1, uint16_t id) {
  for (int y = y0; y <= y1; ++y) {
    for (int x = x0; x <= x1; ++x) mask->at(x, y) = id;
  }
}

int64_t PersonPixels(const InstanceMask& mask) {
  int64_t n = 0;
  for (uint16_t v : mask.data) n += v > 0 ? 1 : 0;
  return n;
}

InstanceMask Morph(const InstanceMask& mask, const std::string& text) {
  return MorphMask(mask, ParseMaskMorphology(text));
}

TEST(MaskMorphologyTest, SquareBlockCountsByHand) {
  // A 3x3 person (x, y in 2..4) in a 7x7 image.
  InstanceMask mask(7, 7);
  Fill(&mask, 2, 2, 4, 4, 1);
  EXPECT_EQ(PersonPixels(Morph(mask, "erode:0")), 9);
  EXPECT_EQ(PersonPixels(Morph(mask, "erode:1")), 1);  // only the centre's window is all person
  EXPECT_EQ(Morph(mask, "erode:1").at(3, 3), 1);
  EXPECT_EQ(PersonPixels(Morph(mask, "erode:2")), 0);
  EXPECT_EQ(PersonPixels(Morph(mask, "dilate:1")), 25);  // x, y in 1..5
  EXPECT_EQ(PersonPixels(Morph(mask, "dilate:2")), 49);  // the whole image
  EXPECT_EQ(PersonPixels(Morph(mask, "dilate:4")), 49);  // clipped to the image
  EXPECT_EQ(Morph(mask, "dilate:1").at(0, 0), 0);
  EXPECT_EQ(Morph(mask, "dilate:1").at(1, 1), 1);
}

TEST(MaskMorphologyTest, PlusShapeCountsByHand) {
  // A plus of 5 pixels around (4, 4) in a 9x9 image.
  InstanceMask mask(9, 9);
  for (auto [x, y] : {std::pair{4, 3}, {3, 4}, {4, 4}, {5, 4}, {4, 5}}) mask.at(x, y) = 3;
  // The union of the 3x3 squares around the 5 pixels: the 5x5 square x, y in 2..6 without its
  // four corners.
  const InstanceMask dilated = Morph(mask, "dilate:1");
  EXPECT_EQ(PersonPixels(dilated), 21);
  EXPECT_EQ(dilated.at(2, 2), 0);
  EXPECT_EQ(dilated.at(3, 3), 3);
  EXPECT_EQ(dilated.at(2, 4), 3);
  // Every window of a plus pixel holds a background pixel.
  EXPECT_EQ(PersonPixels(Morph(mask, "erode:1")), 0);
}

TEST(MaskMorphologyTest, BorderIsIgnoredAndIdsKept) {
  // A 2x2 person in the corner: (0, 0)'s window clipped to the image is all person.
  InstanceMask mask(6, 4);
  Fill(&mask, 0, 0, 1, 1, 2);
  const InstanceMask eroded = Morph(mask, "erode:1");
  EXPECT_EQ(PersonPixels(eroded), 1);
  EXPECT_EQ(eroded.at(0, 0), 2);
  // Two instances two columns apart: the gap takes the larger id, each keeps its own pixels.
  InstanceMask two(6, 1);
  two.at(1, 0) = 5;
  two.at(4, 0) = 7;
  const InstanceMask dilated = Morph(two, "dilate:1");
  EXPECT_EQ(dilated.at(0, 0), 5);
  EXPECT_EQ(dilated.at(1, 0), 5);
  EXPECT_EQ(dilated.at(2, 0), 5);
  EXPECT_EQ(dilated.at(3, 0), 7);
  EXPECT_EQ(dilated.at(4, 0), 7);
  EXPECT_EQ(dilated.at(5, 0), 7);
  const InstanceMask wider = Morph(two, "dilate:2");
  EXPECT_EQ(wider.at(2, 0), 7);  // both ids are within 2 px: the larger wins
  EXPECT_EQ(wider.at(1, 0), 5);
}

TEST(MaskMorphologyTest, ParseRefusesBadText) {
  EXPECT_EQ(ParseMaskMorphology("dilate:4").radius_px, 4);
  EXPECT_EQ(ParseMaskMorphology("erode:2").operation, "erode");
  for (const char* bad : {"", "erode", "erode:", "open:1", "erode:-1", "dilate:x", "erode:1:2"}) {
    EXPECT_THROW(ParseMaskMorphology(bad), Error) << bad;
  }
}

}  // namespace
}  // namespace dnd
