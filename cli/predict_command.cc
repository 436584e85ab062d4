#include <cstdio>
#include <filesystem>
#include <map>
#include <memory>
#include <optional>

#include <nlohmann/json.hpp>

#include "cli/commands.h"
#include "model/trainer.h"
#include "pack/pack_format.h"
#include "util/error.h"
#include "util/file_util.h"
#include "util/option_parser.h"
#include "util/progress.h"
#ifdef DND_PREDICT_GUIDED
#include "benchmark/baselines/joint_bilateral_upsample.h"
#include "benchmark/baselines/sparse_anchor.h"
#include "core/split.h"
#include "core_io/depth_io.h"
#include "core_io/image_io.h"
#endif

namespace dnd {
namespace {

#ifdef DND_PREDICT_GUIDED
// The test pack's split (checked to be the one the pack was made from) and its frames by id.
struct PackSplit {
  std::shared_ptr<Split> split;
  std::shared_ptr<std::map<std::string, size_t>> by_id;

  // Returns the frame record of `id`; throws dnd::Error when the split lacks it.
  const FrameRecord& Frame(const std::string& id) const {
    const auto it = by_id->find(id);
    Check(it != by_id->end(), "frame ", id, ": not in the split");
    return split->frames[it->second];
  }
};

PackSplit ReadPackSplit(const std::string& split_dir, const std::string& pack_dir,
                        const std::string& needed_by) {
  namespace fs = std::filesystem;
  const fs::path manifest_path = fs::path(pack_dir) / kPackManifestFileName;
  const PackManifest m =
      PackManifestFromJson(ReadFileToString(manifest_path), manifest_path.string());
  const std::string dir = split_dir.empty() ? m.split_dir : split_dir;
  Check(fs::exists(fs::path(dir) / "split.json"), dir,
        ": no split.json (the test pack's split, needed by ", needed_by, "; pass --split)");
  Check(SplitHash(dir) == m.split_sha256, dir, ": not the split the test pack ", pack_dir,
        " was made from (split_sha256 differs)");
  PackSplit result;
  result.split = std::make_shared<Split>(ReadSplit(dir));
  result.by_id = std::make_shared<std::map<std::string, size_t>>();
  for (size_t i = 0; i < result.split->frames.size(); ++i) {
    (*result.by_id)[result.split->frames[i].id] = i;
  }
  return result;
}

// Builds the upsampler guided by the RGB of the test pack's split (its frames by id).
void UseGuidedUpsampler(const PackSplit& split, const JointBilateralUpsampleOptions& guided,
                        PredictOptions* o) {
  o->upsampler = [split, guided](const std::string& id, int64_t in_w, int64_t in_h,
                                 const float* inverse_depth, int64_t out_w, int64_t out_h,
                                 float* depth_out) {
    const RgbImage rgb = ReadRgb(split.split->Resolve(split.Frame(id).rgb));
    Check(rgb.width == out_w && rgb.height == out_h, "frame ", id, ": RGB is ", rgb.width, "x",
          rgb.height, ", the prediction ", out_w, "x", out_h);
    JointBilateralUpsampleDepth(inverse_depth, static_cast<int>(in_w), static_cast<int>(in_h), rgb,
                                guided, depth_out);
  };
  o->upsampler_name = JointBilateralUpsampleName(guided);
}

// Builds the refiner that anchors each prediction to its frame's sparse input in the split.
void UseSparseAnchor(const PackSplit& split, const SparseAnchorOptions& anchor, PredictOptions* o) {
  DepthEncoding encoding;
  encoding.format = "auto";
  if (auto it = split.split->info.encodings.find("sparse");
      it != split.split->info.encodings.end()) {
    encoding = it->second;
  }
  o->refiner = [split, anchor, encoding](const std::string& id, int64_t width, int64_t height,
                                         float* depth) {
    const FrameRecord& frame = split.Frame(id);
    if (frame.sparse.empty()) return;
    const DepthMap sparse = ReadDepth(split.split->Resolve(frame.sparse), encoding,
                                      static_cast<int>(width), static_cast<int>(height));
    if (!anchor.people || frame.mask.empty()) {
      SparseAnchorOptions without_people = anchor;
      without_people.people = false;
      AnchorDepthToSparse(sparse, without_people, depth);
      return;
    }
    const InstanceMask mask = ReadInstanceMask(split.split->Resolve(frame.mask));
    AnchorDepthToSparse(sparse, anchor, depth, &mask);
  };
  int width = 0;
  for (const FrameRecord& frame : split.split->frames) {
    if (frame.partition == Partition::kTest) {
      width = frame.camera.width;
      break;
    }
  }
  o->refiner_name = SparseAnchorName(anchor, width);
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
  std::string anchor_mode = "auto";
  std::string people_mode = "auto";
  SparseAnchorOptions anchor;
  OptionParser parser(
      "dnd predict --model RUN --pack TEST_PACK --out PRED [--predict-size pack|train|full|WxH] "
      "[--upsampling joint_bilateral|bilinear] [--sparse-anchor auto|none|global|local|multiscale] "
      "[--sparse-anchor-people auto|on|off] [--device D]",
      "Predict depth for every frame of a test pack at the network size --predict-size, "
      "upsampled to the split's image size (guided by its RGB, or bilinearly), optionally anchored "
      "to each frame's sparse input; writes depth.npy and pred.json for `dnd eval`.");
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
  parser.AddChoice("sparse-anchor", &anchor_mode, {"auto", "none", "global", "local", "multiscale"},
                   "Multiply each prediction by its log ratio to the frame's sparse input, once "
                   "per image (global: the median), interpolated by a normalised Gaussian "
                   "(local), or by coarse-to-fine passes of it, each at half the last sigma "
                   "(multiscale); none keeps the network's output; auto is none for runs trained "
                   "with --preset paper, local otherwise.");
  parser.AddDouble("sparse-anchor-sigma-px", &anchor.sigma_px,
                   "Sigma of the local anchoring (multiscale: of its first pass) in split pixels "
                   "(0: width / 32; multiscale width / 4).");
  parser.AddDouble("sparse-anchor-prior", &anchor.prior_points,
                   "Weight of the image's global factor in the local anchoring (multiscale: its "
                   "first pass), in sparse points.");
  parser.AddDouble("sparse-anchor-finest-px", &anchor.finest_sigma_px,
                   "multiscale: the smallest sigma, in split pixels (0: width / 128).");
  parser.AddDouble("sparse-anchor-fine-prior", &anchor.fine_prior_points,
                   "multiscale: the weight of no further change in the passes after the first, "
                   "in sparse points.");
  parser.AddChoice("sparse-anchor-people", &people_mode, {"auto", "on", "off"},
                   "First scale each person instance of the frame's mask by its own sparse "
                   "points (frames without a mask skip it); auto is on unless --sparse-anchor "
                   "resolves to none.");
  parser.AddDouble("sparse-anchor-people-prior", &anchor.people_prior_points,
                   "The people pass's weight of no change, in sparse points.");
  parser.AddFlag("quiet", &quiet, "No progress display.");
  if (!parser.Parse(args)) return 0;
  if (quiet) Progress::SetQuiet(true);
  Check(sigma_spatial > 0 && sigma_colour > 0,
        "--upsample-sigma-spatial and --upsample-sigma-colour must be > 0");
  o.Check();
  if (anchor_mode == "auto") {
    const std::filesystem::path config_path = std::filesystem::path(o.model_dir) / "config.json";
    const nlohmann::json config =
        std::filesystem::exists(config_path)
            ? nlohmann::json::parse(ReadFileToString(config_path), nullptr, false)
            : nlohmann::json();
    const bool paper = config.is_object() && config.value("preset", "") == "paper";
    anchor_mode = paper ? "none" : "local";
  }
  anchor.mode = anchor_mode;
  anchor.people = people_mode == "on" || (people_mode == "auto" && anchor_mode != "none");
  anchor.Check();
#ifdef DND_PREDICT_GUIDED
  std::optional<PackSplit> split;
  const bool anchoring = anchor.mode != "none" || anchor.people;
  if (upsampling == "joint_bilateral" || anchoring) {
    split = ReadPackSplit(
        split_dir, o.pack_dir,
        upsampling == "joint_bilateral" ? "--upsampling joint_bilateral" : "--sparse-anchor");
  }
  if (anchoring) UseSparseAnchor(*split, anchor, &o);
#else
  Check(anchor.mode == "none" && !anchor.people, "--sparse-anchor ", anchor.mode,
        " is not in this build (it needs the benchmark library); pass --sparse-anchor none");
#endif
  if (upsampling == "joint_bilateral") {
#ifdef DND_PREDICT_GUIDED
    JointBilateralUpsampleOptions guided;
    guided.sigma_spatial = sigma_spatial;
    guided.sigma_colour = sigma_colour;
    UseGuidedUpsampler(*split, guided, &o);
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
