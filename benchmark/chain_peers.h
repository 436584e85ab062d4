// The peers of `dnd bench chain`: the programs a user would otherwise run for a stage, each
// measured in the same run on the chain's own data. A peer that cannot run here comes back
// with `skipped` set to the reason; a peer that runs and fails throws dnd::Error.
#pragma once

#include <filesystem>
#include <string>

#include "benchmark/chain_record.h"

namespace dnd {

// benchmark/numpy_metrics.py on the test frames of `split` and the prediction `pred` (stacks
// in memory, the script's own timing of the metric pass): Mpixel/s.
ChainPeer RunNumpyEvalPeer(const std::string& python, const std::filesystem::path& split,
                           const std::filesystem::path& pred, const std::filesystem::path& work);

// benchmark/ip_basic.py (IP-Basic in Python with OpenCV, as its authors wrote it) on the sparse
// maps of the test frames of `split`, timed around the fills: images/s. The note gives the
// largest difference to dnd's own ip_basic prediction `dnd_pred`.
ChainPeer RunPythonIpBasicPeer(const std::string& python, const std::filesystem::path& split,
                               const std::filesystem::path& dnd_pred,
                               const std::filesystem::path& work);

// model/bench/speed.py (the same network in PyTorch Python) with the chain's training size,
// batch and steps: `train` gets train images/s, `infer` inference images/s at batch 1.
void RunPytorchPeer(const std::string& python, const std::string& size, int batch, int steps,
                    int threads, const std::filesystem::path& work, ChainPeer* train,
                    ChainPeer* infer);

// PCL's transformPointCloud and a plain z-buffer over the capture's LiDAR sweeps (the
// bench/pcl_lidar_peer program): points/s.
ChainPeer RunPclLidarPeer(const std::filesystem::path& synth, const std::filesystem::path& work);

}  // namespace dnd
