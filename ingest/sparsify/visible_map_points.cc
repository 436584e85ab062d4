#include "ingest/sparsify/visible_map_points.h"

#include <algorithm>
#include <cmath>
#include <map>

#include "core_io/image_io.h"
#include "ingest/kapture/kapture_ingest_options.h"
#include "ingest/kapture/kapture_sparse_stage.h"
#include "util/error.h"

namespace dnd {

ColmapModel FilterMapPoints(const ColmapModel& model, const Split& split,
                            const MapPointFilterOptions& options, MapPointFilterStats* stats) {
  std::set<int64_t> dropped;
  int64_t without_mask = 0;
  if (options.drop_dynamic_points) {
    for (const auto& [id, image] : model.images) {
      const std::string frame_id =
          image.name.size() > 4 ? image.name.substr(0, image.name.size() - 4) : image.name;
      const int64_t index = split.FindFrame(frame_id);
      if (index < 0 || split.frames[index].mask.empty()) {
        ++without_mask;
        continue;
      }
      InstanceMask mask;
      try {
        mask = ReadInstanceMask(split.Resolve(split.frames[index].mask));
      } catch (const Error&) {
        ++without_mask;
        continue;
      }
      kapture::CollectDynamicPoints(image, mask, &dropped);
    }
  }
  const int64_t dynamic = static_cast<int64_t>(dropped.size());
  KaptureIngestOptions weak_options;
  weak_options.min_track_length = options.min_track_length;
  weak_options.min_triangulation_angle_deg = options.min_triangulation_angle_deg;
  const int64_t weak = kapture::DropWeakPoints(model, weak_options, &dropped);
  ColmapModel out = model;
  for (const int64_t id : dropped) out.points3d.erase(id);
  for (auto& [id, image] : out.images) {
    for (ColmapPoint2D& p : image.points2d) {
      if (p.point3d_id >= 0 && dropped.count(p.point3d_id) != 0) p.point3d_id = -1;
    }
  }
  if (stats != nullptr) {
    stats->model_points = static_cast<int64_t>(model.points3d.size());
    stats->dynamic_points_dropped = dynamic;
    stats->weak_points_dropped = weak;
    stats->images_without_mask = without_mask;
  }
  return out;
}

std::vector<std::string> NearestMapImages(const ColmapModel& model, const Rigid3d& cam_from_world,
                                          int k, double max_angle_deg) {
  const Eigen::Vector3d centre = ProjectionCenter(cam_from_world);
  const Eigen::Vector3d axis = cam_from_world.rotation.inverse() * Eigen::Vector3d::UnitZ();
  const double min_cos = std::cos(max_angle_deg * M_PI / 180.0);
  std::vector<std::pair<double, std::string>> ranked;
  for (const auto& [id, image] : model.images) {
    const Eigen::Vector3d image_axis =
        image.cam_from_world.rotation.inverse() * Eigen::Vector3d::UnitZ();
    if (image_axis.dot(axis) < min_cos) continue;
    ranked.emplace_back((ProjectionCenter(image.cam_from_world) - centre).norm(), image.name);
  }
  std::sort(ranked.begin(), ranked.end());
  std::vector<std::string> names;
  for (size_t i = 0; i < ranked.size() && static_cast<int>(i) < k; ++i)
    names.push_back(ranked[i].second);
  return names;
}

std::vector<Eigen::Vector3d> PointsSeenBy(const ColmapModel& model,
                                          const std::vector<std::string>& names) {
  std::set<int64_t> ids;
  for (const std::string& name : names) {
    const ColmapImage* image = model.FindImageByName(name);
    if (image == nullptr) continue;
    for (const ColmapPoint2D& p : image->points2d) {
      if (p.point3d_id >= 0 && model.points3d.count(p.point3d_id) != 0) ids.insert(p.point3d_id);
    }
  }
  std::vector<Eigen::Vector3d> points;
  points.reserve(ids.size());
  for (const int64_t id : ids) points.push_back(model.points3d.at(id).xyz);
  return points;
}

}  // namespace dnd
