#pragma once
// The network's implementation behind the boundary that keeps libtorch out of Graft's executables.
//
// libtorch and the ~290 shared libraries it pulls in take about 0.5 s of CPU to map and relocate
// at every process start (2 s under the sanitizers), whether a network is used or not. So the one
// file that includes torch (network_torch.cpp) is built as a module, libgraft_torch.so, that
// network.cpp loads with dlopen the first time a network is made or torch's threads are set:
// `graft query`, the window and every test start without it. No packaged plugin loader does this
// (Boost.DLL would add a dependency for two dlsym calls), hence the few lines by hand.
#include <cstdint>
#include <functional>
#include <vector>

#include "core/correspond/network.hpp"

namespace graft::correspond {

// One network, made by the module. The interface mirrors Network's; predict() is not const since
// torch switches the modules to evaluation mode.
class NetworkBackend {
 public:
  NetworkBackend() = default;
  NetworkBackend(const NetworkBackend&) = delete;
  NetworkBackend& operator=(const NetworkBackend&) = delete;
  virtual ~NetworkBackend() = default;
  virtual void train(const std::vector<TrainSample>& samples, const TrainOptions& options,
                     const std::function<bool(const StepLoss&)>& on_step) = 0;
  virtual Candidates predict(const NetInput& input, int top_k) = 0;
  virtual std::vector<NamedTensor> weights() const = 0;
  virtual void set_weights(const std::vector<NamedTensor>& weights) = 0;
  virtual std::vector<NamedTensor> optimizer_state() const = 0;
  virtual void set_optimizer_state(const std::vector<NamedTensor>& state) = 0;
};

// The module's file name and its two entry points (extern "C", so found by these names). Both
// may throw (InputError for a shape no network has); the module and the executable share one C++
// runtime, so the exception reaches the caller as any other.
inline constexpr const char* kTorchModuleFile = "libgraft_torch.so";
inline constexpr const char* kMakeNetworkSymbol = "graft_torch_make_network";
inline constexpr const char* kSetThreadsSymbol = "graft_torch_set_threads";
using MakeNetworkFunction = NetworkBackend* (*)(const NetShape* shape, std::uint64_t seed);
using SetThreadsFunction = void (*)(int threads);

}  // namespace graft::correspond
