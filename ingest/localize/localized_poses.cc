#include "ingest/localize/localized_poses.h"

#include <nlohmann/json.hpp>

#include <set>

#include "core/split.h"
#include "util/error.h"
#include "util/file_util.h"

namespace dnd {

void WriteLocalizedPoses(const std::filesystem::path& path,
                         const std::vector<LocalizedPose>& poses) {
  std::string text;
  for (const LocalizedPose& pose : poses) {
    nlohmann::json line = {{"id", pose.id},
                           {"status", pose.ok() ? "ok" : "failed"},
                           {"cam_from_world", nullptr},
                           {"inliers", pose.inliers},
                           {"retrieved", pose.retrieved},
                           {"seconds", pose.seconds}};
    if (pose.ok()) line["cam_from_world"] = PoseToJson(*pose.cam_from_world);
    text += line.dump() + "\n";
  }
  WriteFileAtomic(path, text);
}

std::vector<LocalizedPose> ReadLocalizedPoses(const std::filesystem::path& path) {
  Check(std::filesystem::exists(path), path.string(), ": no such poses file");
  std::vector<LocalizedPose> poses;
  std::set<std::string> seen;
  const std::vector<std::string> lines = ReadLines(path);
  for (size_t i = 0; i < lines.size(); ++i) {
    if (lines[i].find_first_not_of(" \t\r") == std::string::npos) continue;
    const std::string where = path.string() + ":" + std::to_string(i + 1);
    nlohmann::json line;
    try {
      line = nlohmann::json::parse(lines[i]);
    } catch (const nlohmann::json::exception& error) {
      Fail(where, ": not JSON (", error.what(), ")");
    }
    Check(line.is_object() && line.contains("id") && line["id"].is_string(), where,
          ": expected an object with a string 'id'");
    LocalizedPose pose;
    pose.id = line["id"].get<std::string>();
    Check(seen.insert(pose.id).second, where, ": query ", pose.id, " appears twice");
    const std::string status = line.value("status", std::string());
    Check(status == "ok" || status == "failed", where, ": status must be ok or failed, got '",
          status, "'");
    if (status == "ok") {
      Check(line.contains("cam_from_world") && line["cam_from_world"].is_object(), where,
            ": status ok needs cam_from_world");
      pose.cam_from_world = PoseFromJson(line["cam_from_world"], where);
    }
    if (line.contains("inliers") && line["inliers"].is_number_integer())
      pose.inliers = line["inliers"].get<int64_t>();
    if (line.contains("retrieved")) {
      Check(line["retrieved"].is_array(), where, ": retrieved must be a list of frame ids");
      for (const auto& id : line["retrieved"]) {
        Check(id.is_string(), where, ": retrieved must be a list of frame ids");
        pose.retrieved.push_back(id.get<std::string>());
      }
    }
    if (line.contains("seconds") && line["seconds"].is_number())
      pose.seconds = line["seconds"].get<double>();
    poses.push_back(std::move(pose));
  }
  return poses;
}

}  // namespace dnd
