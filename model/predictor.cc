// `dnd predict`: runs a trained network on a test pack (declared in model/trainer.h).
#include <torch/torch.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <thread>

#include "model/batch.h"
#include "model/losses.h"
#include "model/mini_json.h"
#include "model/network.h"
#include "model/pack_format.h"
#include "model/trainer.h"
#include "util/error.h"
#include "util/file_util.h"
#include "util/json_writer.h"
#include "util/progress.h"
#include "util/provenance.h"

namespace dnd {

void PredictOptions::Check() const {
  dnd::Check(!model_dir.empty(), "--model is required");
  dnd::Check(!pack_dir.empty(), "--pack is required");
  dnd::Check(!out_dir.empty(), "--out is required");
  dnd::Check(threads >= 0, "--threads must be >= 0");
}

PredictSummary RunPrediction(const PredictOptions& options) {
  namespace fs = std::filesystem;
  options.Check();
  const torch::Device device = ParseDevice(options.device);
  torch::set_num_threads(options.threads > 0
                             ? options.threads
                             : static_cast<int>(std::max(1u, std::thread::hardware_concurrency())));
  const fs::path run(options.model_dir);
  const fs::path config_path = run / "config.json";
  Check(fs::exists(config_path), run.string(), ": not a run folder (no config.json)");
  const std::string source = config_path.string();
  const MiniJson config = ParseMiniJson(ReadFileToString(config_path), source);
  const MiniJson& nj = config.At("network", source);
  NetworkOptions network;
  network.resnet_layers =
      static_cast<int>(nj.At("resnet_layers", source).AsInt(source, "resnet_layers"));
  network.base_channels =
      static_cast<int>(nj.At("base_channels", source).AsInt(source, "base_channels"));
  network.use_depth_encoder =
      nj.At("use_depth_encoder", source).AsBool(source, "use_depth_encoder");
  network.min_depth_m = nj.At("min_depth_m", source).AsDouble(source, "min_depth_m");
  network.max_depth_m = nj.At("max_depth_m", source).AsDouble(source, "max_depth_m");
  const std::string kind = config.At("kind", source).AsString(source, "kind");
  const std::string variant = config.At("variant", source).AsString(source, "variant");

  const PackData pack = ReadPack(options.pack_dir);
  const PackManifest& m = pack.manifest;
  Check(m.partition == "test", options.pack_dir, ": a ", m.partition,
        " pack; `dnd predict` needs a test pack (dnd pack --partition test)");
  const int64_t trained_w = config.At("width", source).AsInt(source, "width");
  const int64_t trained_h = config.At("height", source).AsInt(source, "height");
  if (trained_w != m.width || trained_h != m.height) {
    std::fprintf(stderr, "warning: the model was trained at %lldx%lld, the test pack is %dx%d\n",
                 static_cast<long long>(trained_w), static_cast<long long>(trained_h), m.width,
                 m.height);
  }
  DndNet net(network);
  try {
    torch::load(net, (run / "model.pt").string(), device);
  } catch (const c10::Error& e) {
    Fail((run / "model.pt").string(), ": cannot load the weights (", e.what_without_backtrace(),
         ")");
  }
  net->to(device);
  net->eval();
  torch::NoGradGuard no_grad;

  const std::vector<int64_t> centres = pack.CentreIndices();
  Check(!centres.empty(), options.pack_dir, ": the pack has no centre frames");
  const int32_t* sizes = pack.source_size.As<int32_t>();
  const int64_t out_w = sizes[2 * centres[0]];
  const int64_t out_h = sizes[2 * centres[0] + 1];
  for (int64_t i : centres) {
    Check(sizes[2 * i] == out_w && sizes[2 * i + 1] == out_h, options.pack_dir, ": frame ",
          m.frame_ids[i], " is ", sizes[2 * i], "x", sizes[2 * i + 1], ", the first is ", out_w,
          "x", out_h, "; npy_stack predictions need one image size");
  }
  NpyArray stack =
      MakeNpyArray(NpyDtype::kFloat32, {static_cast<int64_t>(centres.size()), out_h, out_w});
  Progress progress("predict", static_cast<int64_t>(centres.size()));
  double seconds = 0;
  for (size_t c = 0; c < centres.size(); ++c) {
    const Batch b = MakeBatch(pack, {centres[c]}).To(device);
    const auto start = std::chrono::steady_clock::now();
    const torch::Tensor inv = net->forward(b.rgb, b.sparse)[0];
    const torch::Tensor depth = (1.0 / UpsampleTo(inv, out_h, out_w)).to(torch::kCPU).contiguous();
    if (c > 0 || centres.size() == 1) {
      seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    }
    std::memcpy(stack.MutableAs<float>() + c * out_h * out_w, depth.data_ptr<float>(),
                sizeof(float) * out_h * out_w);
    progress.Advance();
  }
  progress.Finish();
  // Pixels the output range clips: within 1 % of either end (a high share at the far end means
  // the range, not the network, decides those depths).
  int64_t at_min = 0, at_max = 0;
  for (int64_t i = 0; i < stack.NumElements(); ++i) {
    const float d = stack.As<float>()[i];
    at_min += d <= 1.01 * network.min_depth_m ? 1 : 0;
    at_max += d >= 0.99 * network.max_depth_m ? 1 : 0;
  }
  const double pixels = static_cast<double>(std::max<int64_t>(1, stack.NumElements()));
  const double share_at_min = static_cast<double>(at_min) / pixels;
  const double share_at_max = static_cast<double>(at_max) / pixels;

  const fs::path out(options.out_dir);
  CreateDirectories(out);
  WriteNpy(out / "depth.npy", stack);
  JsonWriter json;
  json.BeginObject();
  json.Key("kind");
  json.String(kind);
  json.Key("format");
  json.String("npy");
  json.Key("method");
  json.String("dnd-" + variant);
  json.Key("file");
  json.String("depth.npy");
  json.Key("frame_ids");
  json.BeginArray();
  for (int64_t i : centres) json.String(m.frame_ids[i]);
  json.EndArray();
  json.Key("split_hash");
  json.String(m.split_sha256);
  json.Key("split_sha256");
  json.String(m.split_sha256);
  json.Key("width");
  json.Int(out_w);
  json.Key("height");
  json.Int(out_h);
  json.Key("variant");
  json.String(variant);
  json.Key("model");
  json.String(options.model_dir);
  json.Key("depth_range_m");
  json.BeginArray();
  json.Double(network.min_depth_m);
  json.Double(network.max_depth_m);
  json.EndArray();
  json.Key("share_at_min_depth");
  json.Double(share_at_min);
  json.Key("share_at_max_depth");
  json.Double(share_at_max);
  json.EndObject();
  WriteFileAtomic(out / "pred.json", json.str() + "\n");
  Provenance provenance = Provenance::ForCurrentProcess();
  provenance.AddInputFile("model", run / "model.pt");
  provenance.AddInputFile("pack_manifest", fs::path(options.pack_dir) / kPackManifestFileName);
  provenance.AddInputHash("split", m.split_dir, m.split_sha256);
  provenance.versions["libtorch"] = TORCH_VERSION;
  provenance.WriteToDirectory(out);

  PredictSummary summary;
  summary.frames = static_cast<int64_t>(centres.size());
  const int64_t timed = centres.size() > 1 ? summary.frames - 1 : 1;
  summary.ms_per_image = 1000.0 * seconds / static_cast<double>(timed);
  std::printf("predicted %lld frames (%s, %s) at %lldx%lld, %.1f ms/image -> %s\n",
              static_cast<long long>(summary.frames), kind.c_str(), options.device.c_str(),
              static_cast<long long>(out_w), static_cast<long long>(out_h), summary.ms_per_image,
              out.string().c_str());
  std::printf("depth range %.4g .. %.4g m: %.2f %% of pixels at the near end, %.2f %% at the far "
              "end\n",
              network.min_depth_m, network.max_depth_m, 100 * share_at_min, 100 * share_at_max);
  return summary;
}

}  // namespace dnd
