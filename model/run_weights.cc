// Reading a trained run's network (declared in model/run_weights.h).
#include "model/run_weights.h"

#include <torch/torch.h>

#include "util/error.h"
#include "util/file_util.h"
#include "util/json_fields.h"
#include "util/string_util.h"

namespace dnd {

NetworkOptions NetworkOptionsFromConfig(const nlohmann::json& config, const std::string& source) {
  const nlohmann::json& nj = RequireField(config, "network", source);
  const std::string network_source = source + ": network";
  NetworkOptions network;
  network.resnet_layers = static_cast<int>(RequireInt(nj, "resnet_layers", network_source));
  network.base_channels = static_cast<int>(RequireInt(nj, "base_channels", network_source));
  network.use_depth_encoder = RequireBool(nj, "use_depth_encoder", network_source);
  network.min_depth_m = RequireDouble(nj, "min_depth_m", network_source);
  network.max_depth_m = RequireDouble(nj, "max_depth_m", network_source);
  // Runs written before --sparse-input existed used the range scaling.
  if (nj.contains("sparse_input")) {
    network.sparse_input = RequireString(nj, "sparse_input", network_source);
  }
  return network;
}

nlohmann::json ReadRunConfig(const std::filesystem::path& run) {
  const std::filesystem::path config_path = run / "config.json";
  Check(std::filesystem::exists(config_path), run.string(), ": not a run folder (no config.json)");
  return ParseJsonText(ReadFileToString(config_path), config_path.string());
}

NetworkOptions ReadRunNetworkOptions(const std::filesystem::path& run) {
  return NetworkOptionsFromConfig(ReadRunConfig(run), (run / "config.json").string());
}

std::string RunMethodFromConfig(const nlohmann::json& config, const std::string& source) {
  return config.contains("method") ? RequireString(config, "method", source) : std::string("dnd");
}

void LoadRunWeights(const std::filesystem::path& run,
                    const std::shared_ptr<torch::nn::Module>& module, const torch::Device& device) {
  const std::filesystem::path model = run / "model.pt";
  Check(std::filesystem::exists(model), model.string(), ": missing (the run has not finished)");
  try {
    torch::serialize::InputArchive archive;
    archive.load_from(model.string(), device);
    module->load(archive);
  } catch (const c10::Error& e) {
    Fail(model.string(), ": cannot load the weights (", e.what_without_backtrace(), ")");
  }
}

bool IsRunFolder(const std::filesystem::path& path) {
  return std::filesystem::is_directory(path) && std::filesystem::exists(path / "config.json") &&
         std::filesystem::exists(path / "model.pt");
}

void InitialiseWeights(const std::filesystem::path& path, const std::string& method,
                       const NetworkOptions& network, DepthNetwork& net) {
  if (!IsRunFolder(path)) {
    Check(!std::filesystem::is_directory(path), path.string(),
          ": --init-weights names a folder that is not a finished run (config.json and model.pt)");
    Check(!net.rgb_encoder.is_empty(), path.string(), ": --method ", method,
          " has no ImageNet-shaped RGB encoder to load an encoder-weights file into");
    LoadEncoderWeights(net.rgb_encoder, path);
    return;
  }
  const nlohmann::json config = ReadRunConfig(path);
  const std::string source = (path / "config.json").string();
  const NetworkOptions run = NetworkOptionsFromConfig(config, source);
  const std::string run_method = RunMethodFromConfig(config, source);
  std::string differences;
  auto differ = [&](bool same, const std::string& what) {
    if (!same) differences += (differences.empty() ? "" : "; ") + what;
  };
  differ(run_method == method, StrCat("--method ", run_method, " there, ", method, " here"));
  differ(run.resnet_layers == network.resnet_layers,
         StrCat("ResNet", run.resnet_layers, " there, ResNet", network.resnet_layers, " here"));
  differ(run.base_channels == network.base_channels,
         StrCat("base width ", run.base_channels, " there, ", network.base_channels, " here"));
  differ(run.use_depth_encoder == network.use_depth_encoder,
         StrCat("depth encoder ", run.use_depth_encoder ? "on" : "off", " there, ",
                network.use_depth_encoder ? "on" : "off", " here"));
  differ(run.sparse_input == network.sparse_input,
         StrCat("--sparse-input ", run.sparse_input, " there, ", network.sparse_input, " here"));
  Check(differences.empty(), path.string(), ": --init-weights run has another network (",
        differences, ")");
  LoadRunWeights(path, net.module, torch::Device(torch::kCPU));
  if (run.min_depth_m != network.min_depth_m || run.max_depth_m != network.max_depth_m) {
    std::printf(
        "note: --init-weights %s was trained for %.4g .. %.4g m, this run maps to %.4g .. %.4g m\n",
        path.c_str(), run.min_depth_m, run.max_depth_m, network.min_depth_m, network.max_depth_m);
  } else {
    std::printf("initialised every weight from %s\n", (path / "model.pt").c_str());
  }
}

}  // namespace dnd
