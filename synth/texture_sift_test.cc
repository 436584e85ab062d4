// Texture quality: OpenCV SIFT finds many keypoints on the synthetic images and matches them
// between neighbouring frames, as SfM (COLMAP) needs.
#include <gtest/gtest.h>

#include <opencv2/features2d.hpp>
#include <opencv2/imgproc.hpp>

#include <cstdio>

#include "core_io/image_io.h"
#include "synth/presets.h"
#include "synth/rig.h"
#include "synth/scene.h"

namespace dnd {
namespace {

TEST(SynthTexture, SiftFindsAndMatchesKeypoints) {
  const SceneLayout layout = MakePresetLayout("metro", 0, 4.0, 8);
  const SynthScene scene(layout);
  const RigTrajectory trajectory = RigTrajectory::Sample(PresetRigPath(layout), 5.0, 0.01);
  const SynthRig rig = SynthRig::Default(2, 640, 480, 0.01);
  cv::Ptr<cv::SIFT> sift = cv::SIFT::create();
  cv::BFMatcher matcher(cv::NORM_L2);
  int64_t total_keypoints = 0, total_matches = 0, images = 0;
  for (size_t k = 0; k < rig.cameras.size(); ++k) {
    cv::Mat previous_descriptors;
    for (double t : {1.0, 1.2}) {
      RenderSettings settings;
      settings.num_threads = 2;
      settings.noise_seed = static_cast<uint64_t>(t * 10) + 100 * k;
      RenderOutput output;
      const Rigid3d cam_from_world =
          rig.cameras[k].cam_from_rig * trajectory.WorldFromRig(t).Inverse();
      scene.Render(rig.cameras[k].camera, cam_from_world, t, settings, &output);
      cv::Mat gray;
      cv::cvtColor(AsCvMat(output.rgb), gray, cv::COLOR_RGB2GRAY);
      std::vector<cv::KeyPoint> keypoints;
      cv::Mat descriptors;
      sift->detectAndCompute(gray, cv::noArray(), keypoints, descriptors);
      total_keypoints += static_cast<int64_t>(keypoints.size());
      ++images;
      if (!previous_descriptors.empty() && !descriptors.empty()) {
        std::vector<std::vector<cv::DMatch>> knn;
        matcher.knnMatch(previous_descriptors, descriptors, knn, 2);
        for (const auto& pair : knn) {
          if (pair.size() == 2 && pair[0].distance < 0.8f * pair[1].distance) ++total_matches;
        }
      }
      previous_descriptors = descriptors;
    }
  }
  const double keypoints_per_image = static_cast<double>(total_keypoints) / images;
  const double matches_per_pair = static_cast<double>(total_matches) / rig.cameras.size();
  std::printf("SIFT: %.0f keypoints per 640x480 image, %.0f ratio-test matches per frame pair\n",
              keypoints_per_image, matches_per_pair);
  EXPECT_GT(keypoints_per_image, 500);
  EXPECT_GT(matches_per_pair, 150);
}

}  // namespace
}  // namespace dnd
