#include "ingest/localize/pnp_localizer.h"

#include <Eigen/Geometry>
#include <opencv2/calib3d.hpp>
#include <opencv2/core/eigen.hpp>
#include <opencv2/features2d.hpp>

#include <chrono>
#include <map>

#include "ingest/colmap/colmap_database.h"
#include "ingest/localize/bow_retrieval.h"
#include "ingest/localize/query_features.h"
#include "util/error.h"
#include "util/progress.h"
#include "util/string_util.h"

namespace dnd {

namespace fs = std::filesystem;

namespace {

double Seconds(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

cv::Mat DescriptorMat(const ColmapFeatures& features) {
  if (features.xy.empty()) return cv::Mat();
  return cv::Mat(static_cast<int>(features.xy.size()), 128, CV_8U,
                 const_cast<uint8_t*>(features.descriptors.data()))
      .clone();
}

// One map image: its descriptors (all, for retrieval), and those of its keypoints that observe a
// map point with the point's position.
struct MapImage {
  std::string name;
  cv::Mat descriptors;
  cv::Mat point_descriptors;
  std::vector<cv::Point3d> points;
};

std::vector<MapImage> ReadMapImages(const LocalizationProblem& problem) {
  const std::map<std::string, int64_t> ids = ReadColmapImageIds(problem.database);
  std::vector<MapImage> images;
  Progress progress("map features", static_cast<int64_t>(problem.map.images.size()));
  for (const auto& [model_id, image] : problem.map.images) {
    progress.Advance();
    const auto id = ids.find(image.name);
    Check(id != ids.end(), problem.database.string(), ": map image ", image.name,
          " is not in the database");
    const ColmapFeatures features = ReadColmapFeatures(problem.database, id->second);
    Check(features.xy.size() == image.points2d.size(), problem.database.string(), ": image ",
          image.name, " has ", features.xy.size(), " keypoints, the map ", image.points2d.size());
    MapImage entry;
    entry.name = image.name;
    entry.descriptors = DescriptorMat(features);
    for (size_t k = 0; k < image.points2d.size(); ++k) {
      const auto point = problem.map.points3d.find(image.points2d[k].point3d_id);
      if (point == problem.map.points3d.end()) continue;
      entry.point_descriptors.push_back(entry.descriptors.row(static_cast<int>(k)));
      entry.points.emplace_back(point->second.xyz.x(), point->second.xyz.y(),
                                point->second.xyz.z());
    }
    images.push_back(std::move(entry));
  }
  progress.Finish();
  return images;
}

std::string WithoutExtension(const std::string& name) {
  const size_t dot = name.rfind('.');
  return dot == std::string::npos ? name : name.substr(0, dot);
}

// Localizes one query against the retrieved images; returns the pose (empty when it fails).
LocalizedPose LocalizeOne(const LocalizationQuery& query, const ColmapFeatures& features,
                          const std::vector<MapImage>& map, const BowIndex& index,
                          const LocalizeOptions& options) {
  LocalizedPose pose;
  pose.id = query.id;
  const cv::Mat descriptors = DescriptorMat(features);
  if (descriptors.empty()) return pose;
  const std::vector<int> retrieved = index.Query(descriptors, options.top_k);
  for (const int i : retrieved) pose.retrieved.push_back(WithoutExtension(map[i].name));
  // Per query keypoint: the closest passing match (distance, 3D point).
  std::map<int, std::pair<float, cv::Point3d>> best;
  cv::Mat query_float;
  descriptors.convertTo(query_float, CV_32F);
  cv::BFMatcher matcher(cv::NORM_L2);
  for (const int i : retrieved) {
    if (map[i].point_descriptors.rows < 2) continue;
    cv::Mat train;
    map[i].point_descriptors.convertTo(train, CV_32F);
    std::vector<std::vector<cv::DMatch>> knn;
    matcher.knnMatch(query_float, train, knn, 2);
    for (const std::vector<cv::DMatch>& m : knn) {
      if (m.size() < 2 || m[0].distance >= options.ratio * m[1].distance) continue;
      const auto it = best.find(m[0].queryIdx);
      if (it == best.end() || m[0].distance < it->second.first)
        best[m[0].queryIdx] = {m[0].distance, map[i].points[m[0].trainIdx]};
    }
  }
  if (static_cast<int>(best.size()) < options.min_inliers) return pose;
  std::vector<cv::Point3d> object;
  std::vector<cv::Point2d> image;
  for (const auto& [k, match] : best) {
    object.push_back(match.second);
    image.emplace_back(features.xy[k].x(), features.xy[k].y());
  }
  const std::vector<double>& p = query.camera.params;
  const cv::Matx33d K(p[0], 0, p[2], 0, p[1], p[3], 0, 0, 1);
  cv::Mat rvec, tvec;
  std::vector<int> inliers;
  cv::setRNGSeed(0);
  const bool found = cv::solvePnPRansac(
      object, image, K, cv::noArray(), rvec, tvec, false, options.ransac_iterations,
      static_cast<float>(options.ransac_px), 0.9999, inliers, cv::SOLVEPNP_AP3P);
  if (!found || static_cast<int>(inliers.size()) < options.min_inliers) return pose;
  std::vector<cv::Point3d> inlier_object;
  std::vector<cv::Point2d> inlier_image;
  for (const int i : inliers) {
    inlier_object.push_back(object[i]);
    inlier_image.push_back(image[i]);
  }
  cv::solvePnPRefineLM(inlier_object, inlier_image, K, cv::noArray(), rvec, tvec);
  cv::Matx33d R;
  cv::Rodrigues(rvec, R);
  Eigen::Matrix3d rotation;
  cv::cv2eigen(cv::Mat(R), rotation);
  Rigid3d cam_from_world;
  cam_from_world.rotation = Eigen::Quaterniond(rotation).normalized();
  cam_from_world.translation =
      Eigen::Vector3d(tvec.at<double>(0), tvec.at<double>(1), tvec.at<double>(2));
  pose.cam_from_world = cam_from_world;
  pose.inliers = static_cast<int64_t>(inliers.size());
  return pose;
}

}  // namespace

std::vector<LocalizedPose> LocalizeWithPnp(const LocalizationProblem& problem,
                                           const LocalizeOptions& options,
                                           const fs::path& workspace, LocalizationRun* run,
                                           Provenance* provenance) {
  const auto start = std::chrono::steady_clock::now();
  QueryDatabase db = PrepareQueryDatabase(problem, options, workspace);
  const double extraction_per_query = db.seconds / static_cast<double>(problem.queries.size());
  const auto index_start = std::chrono::steady_clock::now();
  const std::vector<MapImage> map = ReadMapImages(problem);
  std::vector<cv::Mat> map_descriptors;
  for (const MapImage& image : map) map_descriptors.push_back(image.descriptors);
  const BowIndex index(map_descriptors, options.bow_words);
  run->seconds_vocab_tree = Seconds(index_start);
  run->notes.push_back(StrCat("bag of words: ", index.num_words(), " words over ", map.size(),
                              " map images (", run->seconds_vocab_tree, " s)"));
  std::vector<LocalizedPose> poses;
  Progress progress("pnp queries", static_cast<int64_t>(problem.queries.size()));
  for (const LocalizationQuery& query : problem.queries) {
    const auto query_start = std::chrono::steady_clock::now();
    const ColmapFeatures features =
        ReadColmapFeatures(db.database, db.query_ids.at(query.image_name));
    LocalizedPose pose = LocalizeOne(query, features, map, index, options);
    pose.seconds = extraction_per_query + Seconds(query_start);
    poses.push_back(std::move(pose));
    progress.Advance();
  }
  progress.Finish();
  run->seconds_queries = Seconds(start) - run->seconds_vocab_tree;
  for (const std::string& line : db.command_lines) provenance->commands.push_back(line);
  provenance->versions["colmap"] = db.colmap.version;
  provenance->versions["opencv"] = CV_VERSION;
  provenance->notes.push_back("colmap: " + db.colmap.banner);
  return poses;
}

}  // namespace dnd
