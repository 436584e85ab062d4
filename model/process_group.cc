#include "model/process_group.h"

#include <torch/torch.h>

#include <chrono>
#include <cstdlib>
#include <exception>
#include <functional>

#include "util/error.h"

#ifdef DND_HAS_C10D_GLOO
#include <torch/csrc/distributed/c10d/ProcessGroupGloo.hpp>
#include <torch/csrc/distributed/c10d/TCPStore.hpp>
#endif
#ifdef DND_HAS_C10D_NCCL
#include <torch/csrc/distributed/c10d/ProcessGroupNCCL.hpp>
#endif

namespace dnd {
namespace {

// The first line of an exception's message (c10::Error without its C++ backtrace).
std::string FirstLine(const std::exception& e) {
  const auto* c10_error = dynamic_cast<const c10::Error*>(&e);
  std::string text = c10_error != nullptr ? c10_error->what_without_backtrace() : e.what();
  const size_t newline = text.find('\n');
  if (newline != std::string::npos) text.resize(newline);
  return text;
}

}  // namespace

// The adapter: the few collectives the trainer needs, as functions over one c10d process group
// of whichever class the LibTorch and backend provide.
struct DistributedGroup::Impl {
  int rank = 0;
  int local_rank = 0;
  int world_size = 1;
  std::string backend;
  int64_t bucket_bytes = 0;
  // Where small tensors for collectives live (NCCL needs them on this rank's GPU).
  torch::Device device = torch::kCPU;
  // Each starts the collective and returns a function that waits for it.
  std::function<std::function<void()>(std::vector<at::Tensor>&)> broadcast;
  std::function<std::function<void()>(std::vector<at::Tensor>&, bool max)> allreduce;
  std::function<void()> barrier;
#ifdef DND_HAS_C10D_GLOO
  c10::intrusive_ptr<c10d::Store> store;
#endif

  std::string Describe() const { return StrCat(backend, ", rank ", rank, " of ", world_size); }

  // Runs `body`, turning any exception into one dnd::Error line that names `what`.
  template <typename Body>
  auto Guard(const char* what, Body&& body) -> decltype(body()) {
    try {
      return body();
    } catch (const Error&) {
      throw;
    } catch (const std::exception& e) {
      Fail("distributed (", Describe(), "): ", what, " failed: ", FirstLine(e));
    }
  }
};

#ifdef DND_HAS_C10D_GLOO
namespace {

// Binds c10d process group `group` (ProcessGroupGloo or ProcessGroupNCCL, 1.13 or 2.x: their
// broadcast, allreduce and barrier have the same shape) to the adapter's functions.
template <typename Group>
void BindCollectives(const c10::intrusive_ptr<Group>& group, DistributedGroup::Impl* impl) {
  impl->broadcast = [group](std::vector<at::Tensor>& tensors) -> std::function<void()> {
    c10d::BroadcastOptions options;
    options.rootRank = 0;
    auto work = group->broadcast(tensors, options);
    return [work] { work->wait(); };
  };
  impl->allreduce = [group](std::vector<at::Tensor>& tensors, bool max) -> std::function<void()> {
    c10d::AllreduceOptions options;
    options.reduceOp = max ? c10d::ReduceOp::MAX : c10d::ReduceOp::SUM;
    auto work = group->allreduce(tensors, options);
    return [work] { work->wait(); };
  };
  impl->barrier = [group] { group->barrier()->wait(); };
}

// The Gloo transport device: GLOO_SOCKET_IFNAME's interface when set (as in PyTorch), the
// loopback when the master is on this machine's loopback, else the address of this host's name.
std::shared_ptr<::gloo::transport::Device> GlooDevice(const DistributedEnv& env) {
  const char* interface = std::getenv("GLOO_SOCKET_IFNAME");
  if (interface != nullptr && *interface != '\0') {
    return c10d::ProcessGroupGloo::createDeviceForInterface(interface);
  }
  if (env.master_addr == "localhost" || env.master_addr.rfind("127.", 0) == 0) {
    return c10d::ProcessGroupGloo::createDeviceForHostname("127.0.0.1");
  }
  return c10d::ProcessGroupGloo::createDefaultDevice();
}

}  // namespace
#endif

void DistributedGroupOptions::Check() const {
  dnd::Check(backend == "gloo" || backend == "nccl", "--backend must be gloo or nccl, got '",
             backend, "'");
  dnd::Check(timeout_s > 0, "--dist-timeout must be > 0 seconds, got ", timeout_s);
  dnd::Check(bucket_bytes >= 1024, "the gradient bucket must be >= 1024 bytes");
}

bool DistributedBackendAvailable(const std::string& backend) {
#ifdef DND_HAS_C10D_GLOO
  if (backend == "gloo") return true;
#endif
#ifdef DND_HAS_C10D_NCCL
  if (backend == "nccl") return true;
#endif
  (void)backend;
  return false;
}

std::unique_ptr<DistributedGroup> DistributedGroup::Connect(
    const DistributedEnv& env, const DistributedGroupOptions& options) {
  options.Check();
  Check(DistributedBackendAvailable(options.backend), "--backend ", options.backend,
        ": this LibTorch (", TORCH_VERSION, ") or build of dnd has no ", options.backend,
        options.backend == "nccl" ? " (Debian's LibTorch is built without NCCL; use --backend gloo)"
                                  : " (configure with libgloo-dev installed)");
  auto impl = std::make_unique<Impl>();
  impl->rank = env.rank;
  impl->local_rank = env.local_rank;
  impl->world_size = env.world_size;
  impl->backend = options.backend;
  impl->bucket_bytes = options.bucket_bytes;
  if (options.backend == "nccl") impl->device = torch::Device(torch::kCUDA, env.local_rank);
#ifdef DND_HAS_C10D_GLOO
  const auto timeout = std::chrono::milliseconds(static_cast<int64_t>(options.timeout_s * 1000.0));
  // Guard() keeps the message's pointer only while it runs.
  const std::string rendezvous =
      StrCat("the rendezvous of ", env.world_size, " ranks at ", env.master_addr, ":",
             env.master_port, " within ", options.timeout_s, " s (--dist-timeout)");
  impl->Guard(rendezvous.c_str(), [&] {
    c10d::TCPStoreOptions store_options;
    store_options.port = static_cast<uint16_t>(env.master_port);
    store_options.isServer = env.rank == 0;
    store_options.numWorkers = static_cast<size_t>(env.world_size);
    store_options.waitWorkers = true;
    store_options.timeout = timeout;
    impl->store = c10::make_intrusive<c10d::TCPStore>(env.master_addr, store_options);
  });
  impl->Guard(rendezvous.c_str(), [&] {
#ifdef DND_HAS_C10D_NCCL
    if (options.backend == "nccl") {
      auto nccl_options = c10d::ProcessGroupNCCL::Options::create();
      nccl_options->timeout = timeout;
      BindCollectives(c10::make_intrusive<c10d::ProcessGroupNCCL>(impl->store, env.rank,
                                                                  env.world_size, nccl_options),
                      impl.get());
      return;
    }
#endif
    auto gloo_options = c10d::ProcessGroupGloo::Options::create(timeout);
    gloo_options->devices.push_back(GlooDevice(env));
    BindCollectives(c10::make_intrusive<c10d::ProcessGroupGloo>(impl->store, env.rank,
                                                                env.world_size, gloo_options),
                    impl.get());
  });
#endif
  std::unique_ptr<DistributedGroup> group(new DistributedGroup(std::move(impl)));
  group->Barrier();
  return group;
}

DistributedGroup::DistributedGroup(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
DistributedGroup::~DistributedGroup() = default;

int DistributedGroup::rank() const { return impl_->rank; }
int DistributedGroup::world_size() const { return impl_->world_size; }
int DistributedGroup::local_rank() const { return impl_->local_rank; }
std::string DistributedGroup::Describe() const { return impl_->Describe(); }

namespace {

// Groups the tensors' indices into runs of one dtype and device of at most `bucket_bytes` each
// (a tensor larger than that is a bucket of its own).
std::vector<std::vector<size_t>> Buckets(const std::vector<at::Tensor>& tensors,
                                         int64_t bucket_bytes) {
  std::vector<std::vector<size_t>> buckets;
  int64_t bytes = 0;
  for (size_t i = 0; i < tensors.size(); ++i) {
    const at::Tensor& t = tensors[i];
    const int64_t size = t.numel() * static_cast<int64_t>(t.element_size());
    const bool same_kind = !buckets.empty() &&
                           tensors[buckets.back().front()].scalar_type() == t.scalar_type() &&
                           tensors[buckets.back().front()].device() == t.device();
    if (buckets.empty() || !same_kind || bytes + size > bucket_bytes) {
      buckets.emplace_back();
      bytes = 0;
    }
    buckets.back().push_back(i);
    bytes += size;
  }
  return buckets;
}

at::Tensor Flatten(const std::vector<at::Tensor>& tensors, const std::vector<size_t>& bucket) {
  std::vector<at::Tensor> parts;
  for (size_t i : bucket) parts.push_back(tensors[i].detach().reshape({-1}));
  return torch::cat(parts);
}

void Unflatten(const at::Tensor& flat, const std::vector<at::Tensor>& tensors,
               const std::vector<size_t>& bucket) {
  int64_t offset = 0;
  for (size_t i : bucket) {
    const int64_t n = tensors[i].numel();
    tensors[i].detach().copy_(flat.narrow(0, offset, n).view_as(tensors[i]));
    offset += n;
  }
}

}  // namespace

void DistributedGroup::BroadcastFromRankZero(const std::vector<at::Tensor>& tensors) {
  torch::NoGradGuard no_grad;
  impl_->Guard("broadcasting rank 0's weights", [&] {
    for (const std::vector<size_t>& bucket : Buckets(tensors, impl_->bucket_bytes)) {
      std::vector<at::Tensor> flat = {Flatten(tensors, bucket)};
      impl_->broadcast(flat)();
      Unflatten(flat[0], tensors, bucket);
    }
  });
}

void DistributedGroup::AverageGradients(const std::vector<at::Tensor>& parameters) {
  torch::NoGradGuard no_grad;
  std::vector<at::Tensor> grads;
  for (at::Tensor p : parameters) {
    if (!p.grad().defined()) p.mutable_grad() = torch::zeros_like(p);
    grads.push_back(p.grad());
  }
  impl_->Guard("all-reducing the gradients", [&] {
    // Every bucket's all-reduce starts before the first is waited for, so they overlap.
    const std::vector<std::vector<size_t>> buckets = Buckets(grads, impl_->bucket_bytes);
    std::vector<std::vector<at::Tensor>> flats;
    std::vector<std::function<void()>> waits;
    flats.reserve(buckets.size());
    for (const std::vector<size_t>& bucket : buckets) {
      flats.push_back({Flatten(grads, bucket)});
      waits.push_back(impl_->allreduce(flats.back(), /*max=*/false));
    }
    for (size_t b = 0; b < buckets.size(); ++b) {
      waits[b]();
      flats[b][0].div_(impl_->world_size);
      Unflatten(flats[b][0], grads, buckets[b]);
    }
  });
}

std::vector<double> DistributedGroup::SumAcrossRanks(const std::vector<double>& values) {
  std::vector<at::Tensor> t = {torch::tensor(values, torch::kFloat64).to(impl_->device)};
  impl_->Guard("summing step statistics", [&] { impl_->allreduce(t, /*max=*/false)(); });
  const at::Tensor sums = t[0].cpu();
  const double* data = sums.data_ptr<double>();
  return std::vector<double>(data, data + values.size());
}

double DistributedGroup::MaxDifferenceFromRankZero(const std::vector<at::Tensor>& tensors) {
  torch::NoGradGuard no_grad;
  std::vector<size_t> all(tensors.size());
  for (size_t i = 0; i < all.size(); ++i) all[i] = i;
  std::vector<at::Tensor> mine;
  for (const at::Tensor& t : tensors) mine.push_back(t.detach().to(impl_->device, torch::kFloat64));
  const at::Tensor own = Flatten(mine, all);
  std::vector<at::Tensor> zero = {own.clone()};
  std::vector<at::Tensor> difference;
  impl_->Guard("comparing the weights with rank 0's", [&] {
    impl_->broadcast(zero)();
    difference = {(own - zero[0]).abs().max().reshape({1})};
    impl_->allreduce(difference, /*max=*/true)();
  });
  return difference[0].item<double>();
}

void DistributedGroup::Barrier() {
  impl_->Guard("waiting at a barrier", [&] { impl_->barrier(); });
}

}  // namespace dnd
