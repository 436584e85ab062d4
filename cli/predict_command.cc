#include <cstdio>
#include <filesystem>
#include <map>
#include <memory>

#include "cli/commands.h"
#include "pack/pack_format.h"
#include "model/trainer.h"
#include "util/error.h"
#include "util/file_util.h"
#include "util/option_parser.h"
#include "util/progress.h"
#ifdef DND_PREDICT_GUIDED
#include "benchmark/baselines/joint_bilateral_upsample.h"
#include "core/split.h"
#include "core_io/image_io.h"
#endif

namespace dnd {
namespace {

#ifdef DND_PREDICT_GUIDED
// Builds the upsampler guided by the RGB of the test pack's split (its frames by id); checks
// that the split is the one the pack was made from.
void UseGuidedUpsampler(const std::string& split_dir,
                        const JointBilateralUpsampleOptions& guided, PredictOptions* o) {
  namespace fs = std::filesystem;
  const fs::path manifest_path = fs::path(o->pack_dir) / kPackManifestFileName;
  const PackManifest m =
      PackManifestFromJson(ReadFileToString(manifest_path), manifest_path.string());
  const std::string dir = split_dir.empty() ? m.split_dir : split_dir;
  Check(fs::exists(fs::path(dir) / "split.json"), dir,
        ": no split.json (the test pack's split, needed by --upsampling joint_bilateral; pass --split)");
  Check(SplitHash(dir) == m.split_sha256, dir, ": not the split the test pack ", o->pack_dir,
        " was made from (split_sha256 differs)");
  auto split = std::make_shared<Split>(ReadSplit(dir));
  auto by_id = std::make_shared<std::map<std::string, size_t>>();
  for (size_t i = 0; i < split->frames.size(); ++i) (*by_id)[split->frames[i].id] = i;
  o->upsampler = [split, by_id, guided](const std::string& id, int64_t in_w, int64_t in_h,
                                        const float* inverse_depth, int64_t out_w, int64_t out_h,
                                        float* depth_out) {
    const auto it = by_id->find(id);
    Check(it != by_id->end(), "frame ", id, ": not in the split");
    const RgbImage rgb = ReadRgb(split->Resolve(split->frames[it->second].rgb));
    Check(rgb.width == out_w && rgb.height == out_h, "frame ", id, ": RGB is ", rgb.width, "x",
          rgb.height, ", the prediction ", out_w, "x", out_h);
    JointBilateralUpsampleDepth(inverse_depth, static_cast<int>(in_w), static_cast<int>(in_h),
                                rgb, guided, depth_out);
  };
  o->upsampler_name = JointBilateralUpsampleName(guided);
}
#endif

}  // namespace

int RunPredictCommand(const CommandArgs& args) {
  PredictOptions o;
  bool quiet = false;
  std::string upsampling = "joint_bilateral";
  std::string split_dir;
  double sigma_spatial = 1.0;
  double sigma_colour = 12.0;
  OptionParser parser(
      "dnd predict --model RUN --pack TEST_PACK --out PRED [--predict-size pack|train|full|WxH] "
      "[--upsampling joint_bilateral|bilinear] [--device D]",
      "Predict depth for every frame of a test pack at the network size --predict-size, "
      "upsampled to the split's image size (guided by its RGB, or bilinearly); writes depth.npy "
      "and pred.json for `dnd eval`.");
  parser.AddString("model", &o.model_dir, "Run folder of `dnd train` (config.json, model.pt).",
                   true);
  parser.AddString("pack", &o.pack_dir, "Test pack from `dnd pack --partition test`.", true);
  parser.AddString("out", &o.out_dir, "Prediction folder to write.", true);
  parser.AddString("device", &o.device, "cpu | cuda | cuda:N.");
  parser.AddInt("threads", &o.threads, "Torch threads (0: all cores).");
  parser.AddString("predict-size", &o.predict_size,
                   "Network input size: pack (the test pack's), train (the training size), full "
                   "(the split's, rounded to multiples of 32) or WxH.");
  parser.AddChoice("upsampling", &upsampling, {"joint_bilateral", "bilinear"},
                   "When the network runs below the split's size: joint_bilateral (guided by the "
                   "split's RGB) or bilinear.");
  parser.AddString("split", &split_dir,
                   "The test pack's split, for the RGB guide (default: the manifest's).");
  parser.AddDouble("upsample-sigma-spatial", &sigma_spatial,
                   "Joint bilateral spatial sigma in network pixels.");
  parser.AddDouble("upsample-sigma-colour", &sigma_colour,
                   "Joint bilateral colour sigma in 8-bit RGB units.");
  parser.AddFlag("quiet", &quiet, "No progress display.");
  if (!parser.Parse(args)) return 0;
  if (quiet) Progress::SetQuiet(true);
  Check(sigma_spatial > 0 && sigma_colour > 0,
        "--upsample-sigma-spatial and --upsample-sigma-colour must be > 0");
  o.Check();
  if (upsampling == "joint_bilateral") {
#ifdef DND_PREDICT_GUIDED
    JointBilateralUpsampleOptions guided;
    guided.sigma_spatial = sigma_spatial;
    guided.sigma_colour = sigma_colour;
    UseGuidedUpsampler(split_dir, guided, &o);
#else
    std::fprintf(stderr,
                 "warning: joint bilateral upsampling is not in this build (it needs the "
                 "benchmark library); upsampling bilinearly\n");
#endif
  }
  RunPrediction(o);
  return 0;
}

}  // namespace dnd
