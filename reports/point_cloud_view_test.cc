#include "reports/point_cloud_view.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <string>

#include "core_io/depth_io.h"
#include "core_io/image_io.h"
#include "metrics/testing/synthetic_eval_data.h"
#include "util/error.h"
#include "util/file_util.h"
#include "util/progress.h"

namespace dnd {
namespace {

namespace fs = std::filesystem;

// 40x30 pinhole camera, f = 20 px, principal point in the middle of the image.
Camera TestCamera() { return Camera::Pinhole(40, 30, 20, 20, 20, 15); }

// A wall at 4 m with a box at 2 m in front of it (x in [10, 20), y in [5, 15)), one pixel with
// no value and one NaN; colour: red channel = x, green = y.
void PlaneAndBox(DepthMap* depth, RgbImage* rgb) {
  *depth = DepthMap(40, 30, 1, 4.0f);
  *rgb = RgbImage(40, 30, 3, 0);
  for (int y = 0; y < 30; ++y) {
    for (int x = 0; x < 40; ++x) {
      if (x >= 10 && x < 20 && y >= 5 && y < 15) depth->at(x, y) = 2.0f;
      rgb->at(x, y, 0) = static_cast<uint8_t>(x);
      rgb->at(x, y, 1) = static_cast<uint8_t>(y);
    }
  }
  depth->at(3, 2) = 0.0f;
  depth->at(4, 2) = std::nanf("");
}

// Returns the share of pixels that are not the views' background.
double ForegroundShare(const RgbImage& image) {
  size_t foreground = 0;
  for (size_t i = 0; i < image.NumPixels(); ++i) {
    for (int c = 0; c < 3; ++c) {
      if (std::abs(int{image.data[3 * i + c]} - int{kViewBackground[c]}) > 2) {
        ++foreground;
        break;
      }
    }
  }
  return static_cast<double>(foreground) / static_cast<double>(image.NumPixels());
}

TEST(PointCloudView, PlaneAndBoxBackProjectToTheirPoints) {
  DepthMap depth;
  RgbImage rgb;
  PlaneAndBox(&depth, &rgb);
  const PointCloud cloud = BackProjectDepth(depth, rgb, TestCamera());
  ASSERT_EQ(cloud.size(), 40u * 30u - 2u);  // the empty and the NaN pixel are left out
  ASSERT_EQ(cloud.colors.size(), cloud.size());
  // Pixel (0, 0): centre (0.5, 0.5), X = (0.5 - 20) / 20 * 4 = -3.9, Y = (0.5 - 15) / 20 * 4.
  EXPECT_FLOAT_EQ(cloud.points_in_cam_m[0][0], -3.9f);
  EXPECT_FLOAT_EQ(cloud.points_in_cam_m[0][1], -2.9f);
  EXPECT_FLOAT_EQ(cloud.points_in_cam_m[0][2], 4.0f);
  // Row 5 starts after 5 full rows less the two holes of row 2; pixel (10, 5) is the box's
  // top-left corner: X = (10.5 - 20) / 20 * 2 = -0.95, Y = (5.5 - 15) / 20 * 2 = -0.95.
  const size_t corner = 5 * 40 - 2 + 10;
  EXPECT_FLOAT_EQ(cloud.points_in_cam_m[corner][0], -0.95f);
  EXPECT_FLOAT_EQ(cloud.points_in_cam_m[corner][1], -0.95f);
  EXPECT_FLOAT_EQ(cloud.points_in_cam_m[corner][2], 2.0f);
  EXPECT_EQ(cloud.colors[corner][0], 10);
  EXPECT_EQ(cloud.colors[corner][1], 5);
  // Pixel (39, 29), the last: X = (39.5 - 20) / 20 * 4 = 3.9, Y = (29.5 - 15) / 20 * 4 = 2.9.
  EXPECT_FLOAT_EQ(cloud.points_in_cam_m.back()[0], 3.9f);
  EXPECT_FLOAT_EQ(cloud.points_in_cam_m.back()[1], 2.9f);
  // Pixel (20, 15), centre (20.5, 15.5), half a pixel right of the optical axis.
  EXPECT_FLOAT_EQ(cloud.points_in_cam_m[15 * 40 - 2 + 20][0], 0.5f / 20 * 4);

  // A stride of 2 keeps pixels (0, 0), (2, 0), ...: 20 x 15 of them, (4, 2) still NaN.
  EXPECT_EQ(BackProjectDepth(depth, rgb, TestCamera(), 2).size(), 20u * 15u - 1u);
  EXPECT_EQ(PointStrideForBudget(40, 30, 1200), 1);
  EXPECT_EQ(PointStrideForBudget(40, 30, 300), 2);
  EXPECT_EQ(PointStrideForBudget(1024, 768, 100000), 3);
  // A map at twice the camera's size back-projects with the rescaled camera.
  DepthMap big(80, 60, 1, 1.0f);
  const PointCloud scaled = BackProjectDepth(big, RgbImage(), TestCamera());
  EXPECT_FLOAT_EQ(scaled.points_in_cam_m[0][0], (0.5f - 40) / 40);
  EXPECT_EQ(scaled.colors[0][0], 160);
}

TEST(PointCloudView, VtpReadsBackWithItsPointsAndColours) {
  DepthMap depth;
  RgbImage rgb;
  PlaneAndBox(&depth, &rgb);
  const PointCloud cloud = BackProjectDepth(depth, rgb, TestCamera());
  const fs::path path = fs::path(DND_BINARY_DIR) / "test_tmp" / "point_cloud_view" / "c.vtp";
  CreateDirectories(path.parent_path());
  WritePointCloudVtp(cloud, path);
  const PointCloud back = ReadPointCloudVtp(path);
  ASSERT_EQ(back.size(), cloud.size());
  ASSERT_EQ(back.colors.size(), cloud.size());
  for (size_t i : {size_t{0}, size_t{5 * 40 - 2 + 10}, cloud.size() - 1}) {
    for (size_t k = 0; k < 3; ++k) {
      EXPECT_FLOAT_EQ(back.points_in_cam_m[i][k], cloud.points_in_cam_m[i][k]);
      EXPECT_EQ(back.colors[i][k], cloud.colors[i][k]);
    }
  }
  EXPECT_THROW(ReadPointCloudVtp(path.parent_path() / "missing.vtp"), Error);
  WriteFileAtomic(path.parent_path() / "bad.vtp", "<VTKFile type=\"PolyData\"");
  EXPECT_THROW(ReadPointCloudVtp(path.parent_path() / "bad.vtp"), Error);
}

TEST(PointCloudView, RendersBothCloudsAndShowsADisplacedBox) {
  const RenderDisplay display;
  if (!display.ok()) GTEST_SKIP() << "no display for VTK: " << display.why_not();
  DepthMap depth;
  RgbImage rgb;
  PlaneAndBox(&depth, &rgb);
  for (uint8_t& v : rgb.data) v = static_cast<uint8_t>(v * 6);
  const PointCloud gt = BackProjectDepth(depth, rgb, TestCamera());
  DepthMap moved = depth;
  for (int y = 5; y < 15; ++y) {
    for (int x = 10; x < 20; ++x) moved.at(x, y) = 3.0f;  // the box 1 m too far
  }
  const PointCloud pred = BackProjectDepth(moved, rgb, TestCamera());
  PointCloudViewOptions options;
  options.view_width = 160;
  options.point_size_px = 4;
  PointCloudPairRenderer renderer(display, options);
  const RgbImage same = renderer.Render(gt, gt, TestCamera(), 4.0);
  ASSERT_EQ(same.width, 320);
  ASSERT_EQ(same.height, 120);
  EXPECT_GT(ForegroundShare(same), 0.05) << display.description();
  // Both halves show the same cloud; a displaced box changes the left half only.
  const RgbImage differ = renderer.Render(pred, gt, TestCamera(), 4.0);
  auto half_differs = [&](int x0) {
    size_t changed = 0;
    for (int y = 0; y < same.height; ++y) {
      for (int x = x0; x < x0 + 160; ++x) {
        for (int c = 0; c < 3; ++c) changed += same.at(x, y, c) != differ.at(x, y, c);
      }
    }
    return changed;
  };
  EXPECT_GT(half_differs(0), 100u);
  EXPECT_EQ(half_differs(160), 0u);
  WriteRgb(fs::path(DND_BINARY_DIR) / "test_tmp" / "point_cloud_view" / "pair.png", differ);
}

// A split of two synthetic frames and one method, for the stage.
std::vector<FigureMethod> OneMethodSplit(const fs::path& dir, Split* split,
                                         EvaluationResult* result,
                                         std::unique_ptr<PredictionSource>* source) {
  Progress::SetQuiet(true);
  fs::remove_all(dir);
  std::vector<SyntheticSplitFrame> frames;
  for (int i = 0; i < 2; ++i) {
    const SyntheticEvalImage image = MakeSyntheticEvalImage(64, 48, 2, 0.1, 40 + i);
    SyntheticSplitFrame frame;
    frame.id = "f" + std::to_string(i);
    frame.gt = image.gt;
    frame.mask = image.mask;
    frame.rgb = image.rgb;
    frame.sparse = SampleSparse(image.gt, 30, 3 + i);
    frames.push_back(frame);
    CreateDirectories(dir / "pred");
    WriteDepth(dir / "pred" / (frame.id + ".tiff"), MakeNoisyPrediction(image.gt, 0.1, 7 + i),
               DefaultDepthEncoding());
  }
  WriteSyntheticSplit(dir / "split", frames, {0.1, 100.0});
  WritePredictionInfo(dir / "pred", PredictionInfo());
  *split = ReadSplit(dir / "split");
  EvaluateOptions options;
  options.method_name = "noisy";
  options.threads = 1;
  options.bootstrap.samples = 50;
  *result = Evaluate(dir / "split", dir / "pred", options);
  *source = std::make_unique<PredictionSource>(PredictionSource::Open(dir / "pred"));
  return {{result, source->get()}};
}

TEST(PointCloudView, StageWritesCloudsAndViewsOrSaysWhyNot) {
  const fs::path dir = fs::path(DND_BINARY_DIR) / "test_tmp" / "point_cloud_view_stage";
  Split split;
  EvaluationResult result;
  std::unique_ptr<PredictionSource> source;
  const std::vector<FigureMethod> methods = OneMethodSplit(dir, &split, &result, &source);
  PointCloudViewOptions options;
  options.view_width = 128;
  const ExampleViews3d views =
      WriteExampleViews3d(split, {"f1", "missing"}, methods, options, dir / "out");
  ASSERT_EQ(views.frames.size(), 1u);
  const FrameViews3d& f1 = views.frames.at("f1");
  ASSERT_EQ(f1.clouds.size(), 2u);
  EXPECT_EQ(f1.clouds[0], "examples/f1_gt.vtp");
  EXPECT_EQ(ReadPointCloudVtp(dir / "out" / f1.clouds[1]).size(), 64u * 48u);
  if (views.note.empty()) {
    ASSERT_EQ(f1.images.size(), 1u);
    EXPECT_EQ(f1.images[0].first, "examples/f1_m0_3d.png");
    EXPECT_GT(ForegroundShare(ReadRgb(dir / "out" / f1.images[0].first)), 0.05);
  } else {
    EXPECT_TRUE(f1.images.empty());
  }

  // Without a display and without Xvfb: the clouds, no PNG, and one line saying why (with
  // DND_NO_GL_RENDER, as the sanitizer CI run sets it, that is the reason given).
  const char* saved = std::getenv("DISPLAY");
  const std::string saved_display = saved != nullptr ? saved : "";
  const char* saved_off = std::getenv("DND_NO_GL_RENDER");
  const std::string saved_off_value = saved_off != nullptr ? saved_off : "";
  unsetenv("DISPLAY");
  unsetenv("DND_NO_GL_RENDER");
  options.display.start_xvfb = false;
  const ExampleViews3d headless =
      WriteExampleViews3d(split, {"f0"}, methods, options, dir / "headless");
  setenv("DND_NO_GL_RENDER", "1", 1);
  const ExampleViews3d turned_off =
      WriteExampleViews3d(split, {"f0"}, methods, options, dir / "turned_off");
  if (saved != nullptr) setenv("DISPLAY", saved_display.c_str(), 1);
  if (saved_off != nullptr) {
    setenv("DND_NO_GL_RENDER", saved_off_value.c_str(), 1);
  } else {
    unsetenv("DND_NO_GL_RENDER");
  }
  EXPECT_EQ(headless.note,
            "3D views not rendered: no X display (DISPLAY is unset); the .vtp point clouds are "
            "written");
  EXPECT_EQ(turned_off.note,
            "3D views not rendered: rendering turned off by DND_NO_GL_RENDER; the .vtp point "
            "clouds are written");
  ASSERT_EQ(headless.frames.at("f0").clouds.size(), 2u);
  EXPECT_TRUE(headless.frames.at("f0").images.empty());
  EXPECT_TRUE(fs::exists(dir / "headless" / "examples" / "f0_m0.vtp"));
  EXPECT_FALSE(fs::exists(dir / "headless" / "examples" / "f0_m0_3d.png"));
}

}  // namespace
}  // namespace dnd
