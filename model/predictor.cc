// `dnd predict`: runs a trained network on a test pack (declared in model/trainer.h).
#include <torch/torch.h>

#include <algorithm>
#include <cmath>
#include <optional>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <thread>

#include "model/baseline_networks.h"
#include "model/batch.h"
#include "model/losses.h"
#include "model/network.h"
#include "model/run_weights.h"
#include "pack/pack_format.h"
#include "model/trainer.h"
#include "util/error.h"
#include "util/file_util.h"
#include "util/json_fields.h"
#include "util/progress.h"
#include "util/provenance.h"
#include "util/string_util.h"

namespace dnd {
namespace {

// Parses "WxH" with multiples of 32; returns false for anything else.
bool ParseNetworkSize(const std::string& text, int64_t* width, int64_t* height) {
  const size_t x = text.find('x');
  if (x == std::string::npos) return false;
  const std::optional<int64_t> w = ParseInt64(text.substr(0, x));
  const std::optional<int64_t> h = ParseInt64(text.substr(x + 1));
  if (!w || !h || *w < 32 || *h < 32 || *w % 32 != 0 || *h % 32 != 0) return false;
  *width = *w;
  *height = *h;
  return true;
}

int64_t NearestMultipleOf32(int64_t n) { return std::max<int64_t>(32, (n + 16) / 32 * 32); }

// Moves the sparse depths of (1, 1, H, W) to the pixel of (1, 1, height, width) they fall in;
// when several fall into one pixel, the one nearest its centre wins (as `dnd pack` resizes).
torch::Tensor ResizeSparse(const torch::Tensor& sparse, int64_t height, int64_t width) {
  const torch::Tensor in = sparse.to(torch::kCPU).contiguous();
  const int64_t h = in.size(2);
  const int64_t w = in.size(3);
  torch::Tensor out = torch::zeros({1, 1, height, width}, in.options());
  std::vector<float> best(static_cast<size_t>(height * width), 1e30f);
  const float* src = in.data_ptr<float>();
  float* dst = out.data_ptr<float>();
  for (int64_t y = 0; y < h; ++y) {
    for (int64_t x = 0; x < w; ++x) {
      const float d = src[y * w + x];
      if (d <= 0) continue;
      const double u = (x + 0.5) * static_cast<double>(width) / w;
      const double v = (y + 0.5) * static_cast<double>(height) / h;
      const int64_t tx = std::min(width - 1, static_cast<int64_t>(u));
      const int64_t ty = std::min(height - 1, static_cast<int64_t>(v));
      const float distance =
          static_cast<float>(std::hypot(u - (tx + 0.5), v - (ty + 0.5)));
      if (distance < best[ty * width + tx]) {
        best[ty * width + tx] = distance;
        dst[ty * width + tx] = d;
      }
    }
  }
  return out.to(sparse.device());
}

// Resizes RGB (1, 3, H, W): area averaging when shrinking, bilinear otherwise.
torch::Tensor ResizeRgb(const torch::Tensor& rgb, int64_t height, int64_t width) {
  namespace F = torch::nn::functional;
  if (height <= rgb.size(2) && width <= rgb.size(3)) {
    return F::interpolate(rgb, F::InterpolateFuncOptions()
                                   .size(std::vector<int64_t>{height, width})
                                   .mode(torch::kArea));
  }
  return F::interpolate(rgb, F::InterpolateFuncOptions()
                                 .size(std::vector<int64_t>{height, width})
                                 .mode(torch::kBilinear)
                                 .align_corners(false));
}

}  // namespace

void PredictOptions::Check() const {
  dnd::Check(!model_dir.empty(), "--model is required");
  dnd::Check(!pack_dir.empty(), "--pack is required");
  dnd::Check(!out_dir.empty(), "--out is required");
  dnd::Check(threads >= 0, "--threads must be >= 0");
  int64_t w = 0, h = 0;
  dnd::Check(predict_size == "pack" || predict_size == "train" || predict_size == "full" ||
                 ParseNetworkSize(predict_size, &w, &h),
             "--predict-size must be pack, train, full or WxH with multiples of 32, got '",
             predict_size, "'");
}

PredictSummary RunPrediction(const PredictOptions& options) {
  namespace fs = std::filesystem;
  options.Check();
  const torch::Device device = ParseDevice(options.device);
  torch::set_num_threads(options.threads > 0
                             ? options.threads
                             : static_cast<int>(std::max(1u, std::thread::hardware_concurrency())));
  const fs::path run(options.model_dir);
  const std::string source = (run / "config.json").string();
  const nlohmann::json config = ReadRunConfig(run);
  const NetworkOptions network = NetworkOptionsFromConfig(config, source);
  const std::string kind = RequireString(config, "kind", source);
  const std::string variant = RequireString(config, "variant", source);
  const std::string method = RunMethodFromConfig(config, source);

  const PackData pack = ReadPack(options.pack_dir);
  const PackManifest& m = pack.manifest;
  Check(m.partition == "test", options.pack_dir, ": a ", m.partition,
        " pack; `dnd predict` needs a test pack (dnd pack --partition test)");
  const int64_t trained_w = RequireInt(config, "width", source);
  const int64_t trained_h = RequireInt(config, "height", source);
  DepthNetwork net = MakeDepthNetwork(method, network);
  LoadRunWeights(run, net.module, device);
  net.module->to(device);
  net.module->eval();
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
  int64_t net_w = m.width, net_h = m.height;
  if (options.predict_size == "train") {
    net_w = trained_w;
    net_h = trained_h;
  } else if (options.predict_size == "full") {
    net_w = NearestMultipleOf32(out_w);
    net_h = NearestMultipleOf32(out_h);
  } else if (options.predict_size != "pack") {
    ParseNetworkSize(options.predict_size, &net_w, &net_h);
  }
  const bool upsample = net_w != out_w || net_h != out_h;
  // The guided upsampler only enlarges; a network above the split's size in either side is
  // resampled bilinearly instead.
  const bool guided = upsample && options.upsampler && net_w <= out_w && net_h <= out_h;
  const std::string upsampling =
      !upsample ? "none"
                : (guided ? options.upsampler_name
                          : (net_w > out_w || net_h > out_h ? "bilinear (downsampling)"
                                                            : "bilinear"));
  std::printf("network at %lldx%lld (trained at %lldx%lld, test pack %dx%d, split %lldx%lld), "
              "upsampling: %s, sparse anchor: %s\n",
              static_cast<long long>(net_w), static_cast<long long>(net_h),
              static_cast<long long>(trained_w), static_cast<long long>(trained_h), m.width,
              m.height, static_cast<long long>(out_w), static_cast<long long>(out_h),
              upsampling.c_str(), options.refiner ? options.refiner_name.c_str() : "none");
  NpyArray stack =
      MakeNpyArray(NpyDtype::kFloat32, {static_cast<int64_t>(centres.size()), out_h, out_w});
  Progress progress("predict", static_cast<int64_t>(centres.size()));
  double seconds = 0;
  for (size_t c = 0; c < centres.size(); ++c) {
    const Batch b = MakeBatch(pack, {centres[c]}).To(device);
    const auto start = std::chrono::steady_clock::now();
    torch::Tensor rgb = b.rgb, sparse = b.sparse;
    if (net_w != m.width || net_h != m.height) {
      rgb = ResizeRgb(rgb, net_h, net_w);
      sparse = ResizeSparse(sparse, net_h, net_w);
    }
    const torch::Tensor inv = net.forward(rgb, sparse)[0];
    float* slice = stack.MutableAs<float>() + c * out_h * out_w;
    if (guided) {
      const torch::Tensor low = inv.to(torch::kCPU).contiguous();
      options.upsampler(m.frame_ids[centres[c]], net_w, net_h, low.data_ptr<float>(), out_w,
                        out_h, slice);
    } else {
      const torch::Tensor depth =
          (1.0 / UpsampleTo(inv, out_h, out_w)).to(torch::kCPU).contiguous();
      std::memcpy(slice, depth.data_ptr<float>(), sizeof(float) * out_h * out_w);
    }
    if (options.refiner) options.refiner(m.frame_ids[centres[c]], out_w, out_h, slice);
    if (c > 0 || centres.size() == 1) {
      seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    }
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
  nlohmann::ordered_json json;
  json["kind"] = kind;
  json["format"] = "npy";
  json["method"] = method == "dnd" ? "dnd-" + variant : method;
  json["training_method"] = method;
  json["file"] = "depth.npy";
  json["frame_ids"] = nlohmann::ordered_json::array();
  for (int64_t i : centres) json["frame_ids"].push_back(m.frame_ids[i]);
  json["split_hash"] = m.split_sha256;
  json["split_sha256"] = m.split_sha256;
  json["width"] = out_w;
  json["height"] = out_h;
  json["variant"] = variant;
  json["model"] = options.model_dir;
  json["depth_range_m"] = {network.min_depth_m, network.max_depth_m};
  json["share_at_min_depth"] = share_at_min;
  json["share_at_max_depth"] = share_at_max;
  json["network_size"] = {net_w, net_h};
  json["upsampling"] = upsampling;
  json["sparse_anchor"] = options.refiner ? options.refiner_name : std::string("none");
  WriteFileAtomic(out / "pred.json", DumpJsonLine(json));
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
