// The localization chain on a small synthetic metro capture (seed 5, not a held-out seed):
// ingest with the map built from the train frames only, one query image blanked, then
// `dnd localize` (colmap and pnp), `dnd sparsify --from-model --poses`, `dnd baseline` on the
// localized variant and `dnd eval --allow-missing`. The blanked query must fail, get no sparse
// input and be counted as missing by eval, while the other queries are evaluated.
#include <gtest/gtest.h>

#include <sys/wait.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>

#include <nlohmann/json.hpp>

#include "cli/dnd_process_testing.h"
#include "core/split.h"
#include "core_io/image_io.h"
#include "ingest/localize/localized_poses.h"
#include "util/file_util.h"

namespace dnd {
namespace {

namespace fs = std::filesystem;

nlohmann::json ReadJson(const fs::path& path) {
  return nlohmann::json::parse(ReadFileToString(path));
}

TEST(LocalizeChain, LocalizeSparsifyBaselineEvalWithABlankedQuery) {
  const fs::path dir = fs::path(DND_BINARY_DIR) / "test_tmp" / "localize_chain";
  fs::remove_all(dir);
  fs::create_directories(dir);
  const std::string d = dir.string();
  testing_dnd::RunResult r =
      testing_dnd::RunDndWords("synth --preset metro --out " + d +
                               "/synth --frames 30 --cameras 2 --width "
                               "320 --height 240 --seed 5 --threads 2 --no-ply");
  ASSERT_EQ(r.exit_code, 0) << r.out;
  // Every fourth frame of each camera is a query: the map (the other frames) surrounds them.
  std::string list;
  for (int cam = 0; cam < 2; ++cam) {
    for (int i = 2; i < 30; i += 4) {
      char id[32];
      std::snprintf(id, sizeof(id), "cam%d_%06d", cam, i);
      list += std::string(id) + "\n";
    }
  }
  WriteFileAtomic(dir / "test_list.txt", list);
  r = testing_dnd::RunDndWords("ingest kapture --input " + d + "/synth/kapture --masks " + d +
                               "/synth/oracle/kapture/masks --out " + d + "/split --test-list " +
                               d + "/test_list.txt --map-images train");
  ASSERT_EQ(r.exit_code, 0) << r.out;
  const Split before = ReadSplit(dir / "split");
  const std::string blanked = "cam1_000010";
  const int64_t index = before.FindFrame(blanked);
  ASSERT_GE(index, 0);
  ASSERT_EQ(before.frames[index].partition, Partition::kTest);
  const Camera& camera = before.frames[index].camera;
  WriteRgb(before.Resolve(before.frames[index].rgb), RgbImage(camera.width, camera.height, 3, 0));

  r = testing_dnd::RunDndWords("localize --split " + d + "/split --out " + d +
                               "/loc --method colmap");
  ASSERT_EQ(r.exit_code, 0) << r.out;
  int64_t ok = 0, queries = 0;
  for (const LocalizedPose& pose : ReadLocalizedPoses(dir / "loc" / "poses.jsonl")) {
    ++queries;
    if (pose.id == blanked) {
      EXPECT_FALSE(pose.ok()) << "the blanked query got a pose";
    } else {
      ok += pose.ok() ? 1 : 0;
    }
  }
  EXPECT_EQ(queries, 14);
  EXPECT_GE(ok, 10) << r.out;
  const nlohmann::json summary = ReadJson(dir / "loc" / "summary.json");
  EXPECT_GE(summary["failed"].get<int64_t>(), 1);
  EXPECT_GE(summary["recall_kapture"][2]["recall"].get<double>(), 0.7) << summary.dump();
  const nlohmann::json provenance = ReadJson(dir / "loc" / "provenance.json");
  EXPECT_EQ(provenance["versions"]["colmap"], "3.8");
  EXPECT_NE(provenance["commands"].dump().find("image_registrator"), std::string::npos);

  r = testing_dnd::RunDndWords("localize --split " + d + "/split --out " + d +
                               "/loc_pnp --method pnp");
  ASSERT_EQ(r.exit_code, 0) << r.out;
  int64_t pnp_ok = 0;
  for (const LocalizedPose& pose : ReadLocalizedPoses(dir / "loc_pnp" / "poses.jsonl")) {
    if (pose.id == blanked) {
      EXPECT_FALSE(pose.ok());
    }
    pnp_ok += pose.ok() ? 1 : 0;
  }
  EXPECT_GE(pnp_ok, 7) << r.out;

  r = testing_dnd::RunDndWords("sparsify --split " + d + "/split --from-model --poses " + d +
                               "/loc/poses.jsonl --sparse-variant localized");
  ASSERT_EQ(r.exit_code, 0) << r.out;
  r = testing_dnd::RunDndWords(
      "sparsify --split " + d + "/split --from-model --poses " + d +
      "/loc/poses.jsonl --pose-source known --sparse-variant known_pose_same_map");
  ASSERT_EQ(r.exit_code, 0) << r.out;
  const Split after = ReadSplit(dir / "split");
  EXPECT_EQ(after.info.sparse_variants.at("localized").pose_source, "localized");
  EXPECT_EQ(after.frames[after.FindFrame(blanked)].sparse_variants.count("localized"), 0u);
  EXPECT_EQ(after.frames[after.FindFrame(blanked)].sparse_variants.count("known_pose_same_map"),
            1u);

  r = testing_dnd::RunDndWords("baseline --method nearest --split " + d +
                               "/split --sparse-variant localized --out " + d + "/pred");
  ASSERT_EQ(r.exit_code, 0) << r.out;
  r = testing_dnd::RunDndWords("eval --split " + d + "/split --pred " + d + "/pred --out " + d +
                               "/result.json --allow-missing");
  ASSERT_EQ(r.exit_code, 0) << r.out;
  const nlohmann::json result = ReadJson(dir / "result.json");
  const int64_t missing = result["counts"]["missing_predictions"].get<int64_t>();
  EXPECT_GE(missing, 1);
  EXPECT_NE(result["missing_frame_ids"].dump().find(blanked), std::string::npos);
  EXPECT_EQ(result["counts"]["evaluated"].get<int64_t>() + missing,
            result["counts"]["test_frames"].get<int64_t>());
  EXPECT_GE(result["counts"]["evaluated"].get<int64_t>(), 10);
}

}  // namespace
}  // namespace dnd
