// The ground truth's quality bar on people (issue 12), measured by `dnd audit gt` on captures
// of the synthetic generator: the default metro seed, the store preset and another metro seed
// (none of them in the held-out seeds 20-49). Each capture is ingested twice, with the default
// ground truth and with the test before issue 12 (--gt-occlusion disc --gt-person none
// --gt-near-window 0 --gt-skirt 0), so that the background coverage is compared with it.
#include <gtest/gtest.h>

#ifdef DND_HAVE_SYNTH

#include <cstdio>
#include <filesystem>

#include "core/split.h"
#include "ingest/audit/gt_audit.h"
#include "ingest/kapture/kapture_ingest.h"
#include "synth/synth.h"
#include "util/progress.h"
#include "util/provenance.h"

namespace dnd {
namespace {

namespace fs = std::filesystem;

struct Audits {
  OracleAudit now, before;
};

Audits GenerateIngestAudit(const std::string& preset, int64_t seed) {
  Progress::SetQuiet(true);
  const fs::path dir = fs::path(DND_BINARY_DIR) / "test_tmp" /
                       ("gt_audit_" + preset + "_" + std::to_string(seed));
  SynthOptions synth;
  synth.preset = preset;
  synth.seed = seed;
  synth.frames = 16;
  synth.cameras = 2;
  synth.scene_ply = false;
  synth.overwrite = true;
  synth.threads = 2;
  GenerateCapture(synth, dir);
  Audits audits;
  for (const bool before : {false, true}) {
    KaptureIngestOptions options;
    options.input = dir / "kapture";
    options.out = dir / (before ? "split_before" : "split");
    options.masks = dir / "oracle" / "kapture" / "masks";
    options.mask_source = "oracle";
    options.world_up = Eigen::Vector3d(0, 0, 1);  // the generator's (oracle/scene.json)
    options.sparse = "none";
    if (before) {
      options.gt.projection.occlusion = "disc";
      options.gt.projection.person.enabled = false;
      options.gt.projection.near_window_s = 0;
      options.gt.projection.skirt_fraction = 0;
    }
    IngestKapture(options, Provenance::ForCurrentProcess());
    const OracleAudit audit = AuditAgainstOracle(ReadSplit(options.out), dir, OracleAuditOptions());
    for (const char* region : {"F", "B"}) {
      std::printf("%s seed %lld %s %s\n", preset.c_str(), static_cast<long long>(seed),
                  before ? "before" : "now   ",
                  AuditSummaryLine(audit.Find(region, "all", "all")).c_str());
    }
    (before ? audits.before : audits.now) = audit;
  }
  return audits;
}

double Share(int64_t part, int64_t whole) { return static_cast<double>(part) / whole; }

void ExpectPersonBar(const Audits& audits) {
  const AuditBucket& f = audits.now.Find("F", "all", "all");
  ASSERT_GT(f.covered, 1000);
  EXPECT_GE(Share(f.within_10, f.covered), 0.95);
  EXPECT_LE(Share(f.far_10, f.covered), 0.01);
  EXPECT_GE(Share(f.covered, f.region_pixels), 0.016);
  // Before issue 12, a third or more of the person pixels carried the wall behind them.
  const AuditBucket& f_before = audits.before.Find("F", "all", "all");
  EXPECT_GT(Share(f_before.far_10, f_before.covered), 0.1);
}

void ExpectBackground(const Audits& audits, double min_within_5, double min_coverage_ratio) {
  const AuditBucket& b = audits.now.Find("B", "all", "all");
  const AuditBucket& b_before = audits.before.Find("B", "all", "all");
  EXPECT_GE(Share(b.within_5, b.covered), min_within_5);
  EXPECT_GE(static_cast<double>(b.covered),
            min_coverage_ratio * static_cast<double>(b_before.covered));
}

TEST(GroundTruthAudit, MetroDefaultSeed) {
  const Audits audits = GenerateIngestAudit("metro", 1);
  ExpectPersonBar(audits);
  ExpectBackground(audits, 0.99, 0.9);
}

TEST(GroundTruthAudit, MetroOtherSeed) {
  const Audits audits = GenerateIngestAudit("metro", 11);
  ExpectPersonBar(audits);
  ExpectBackground(audits, 0.99, 0.9);
}

TEST(GroundTruthAudit, Store) {
  const Audits audits = GenerateIngestAudit("store", 2);
  ExpectPersonBar(audits);
  // Shelves the LiDAR sees over leave background points the camera cannot see, mostly beside
  // depth edges on single points: the edge test (--gt-edge-points 2) drops those, and on this
  // test's capture (16 frames x 2 cameras) the background is 99.23 % within 5 % at 90.4 % of
  // the coverage before it (98.7 % at 89.1 % without it).
  ExpectBackground(audits, 0.99, 0.9);
}

}  // namespace
}  // namespace dnd

#else
TEST(GroundTruthAudit, NeedsTheSyntheticGenerator) {
  GTEST_SKIP() << "built without the synth library";
}
#endif
