// Reading a trained run's network: its settings from config.json and its weights from model.pt,
// for `dnd predict` and for `dnd train --init-weights RUN` (pretraining on other data).
#pragma once

#include <filesystem>
#include <string>

#include <nlohmann/json.hpp>

#include "model/baseline_networks.h"
#include "model/network.h"

namespace dnd {

// The network of a run, from config.json's "network" object (`source` names the file in errors).
NetworkOptions NetworkOptionsFromConfig(const nlohmann::json& config, const std::string& source);

// Reads RUN/config.json; throws dnd::Error when RUN is not a run folder or the file is not JSON.
nlohmann::json ReadRunConfig(const std::filesystem::path& run);

// Reads RUN/config.json's network settings; throws dnd::Error when RUN is not a run folder.
NetworkOptions ReadRunNetworkOptions(const std::filesystem::path& run);

// The method of a run's config.json ("dnd" for runs written before --method existed).
std::string RunMethodFromConfig(const nlohmann::json& config, const std::string& source);

// Loads RUN/model.pt into `module` on `device`; throws dnd::Error naming the file when it is
// missing or does not fit the network.
void LoadRunWeights(const std::filesystem::path& run,
                    const std::shared_ptr<torch::nn::Module>& module, const torch::Device& device);

// True when `path` is a run folder (config.json and model.pt), which `--init-weights` loads
// whole; any other path is an encoder-weights archive (LoadEncoderWeights).
bool IsRunFolder(const std::filesystem::path& path);

// Initialises `net` (the `method` network built with `network`) from `path`: every weight of a
// run folder's model.pt, after checking that the run's method, encoder depth, width, depth
// encoder and sparse-input scaling match (each difference named in the error); otherwise the
// RGB encoder only, from an encoder-weights archive (refused for a network without one).
void InitialiseWeights(const std::filesystem::path& path, const std::string& method,
                       const NetworkOptions& network, DepthNetwork& net);

}  // namespace dnd
