// Network, torch-free: it forwards to the network that libgraft_torch.so makes, loading the module
// on first use (network_backend.hpp).
#include <dlfcn.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <vector>

#include "core/correspond/network.hpp"
#include "core/correspond/network_backend.hpp"

namespace graft::correspond {

struct Network::Impl {
  NetShape shape;
  std::unique_ptr<NetworkBackend> backend;
};

namespace {

struct TorchModule {
  MakeNetworkFunction make = nullptr;
  SetThreadsFunction set_threads = nullptr;
};

std::filesystem::path executable_folder() {
  std::vector<char> buffer(4096);
  const ssize_t n = readlink("/proc/self/exe", buffer.data(), buffer.size() - 1);
  if (n <= 0) return {};
  return std::filesystem::path(std::string(buffer.data(), static_cast<std::size_t>(n))).parent_path();
}

// Where the module may be: $GRAFT_TORCH_MODULE (a file), beside the executable (the build folder,
// where graft and graft_tests are linked), and the build folder this file was compiled for.
std::vector<std::filesystem::path> module_candidates() {
  std::vector<std::filesystem::path> out;
  if (const char* env = std::getenv("GRAFT_TORCH_MODULE"); env && *env) return {env};
  if (const auto here = executable_folder(); !here.empty()) out.push_back(here / kTorchModuleFile);
#ifdef GRAFT_TORCH_MODULE_DIR
  out.push_back(std::filesystem::path(GRAFT_TORCH_MODULE_DIR) / kTorchModuleFile);
#endif
  return out;
}

TorchModule load_torch_module() {
  // libgomp (torch's intra-op threads; loaded with the module, read at its load) otherwise keeps
  // its idle threads spinning, and between torch's parallel regions they spin on the cores that
  // OpenBLAS's own threads need for the products: on 2 cores the 15k-vertex pair's network took
  // 8.4 s of CPU (16.2 s wall) so, 1.9 s (2.9 s) with passive waiting (docs/CORRESPONDENCE.md).
  // A value the user set is kept.
  setenv("OMP_WAIT_POLICY", "PASSIVE", 0);
  std::string tried;
  for (const auto& path : module_candidates()) {
    std::error_code ec;
    if (!std::filesystem::is_regular_file(path, ec)) {
      tried += (tried.empty() ? "" : ", ") + path.string() + " (missing)";
      continue;
    }
    // Never closed: the networks it made live in its code until the process ends.
    void* handle = dlopen(path.c_str(), RTLD_NOW | RTLD_LOCAL);
    if (!handle) {
      const char* why = dlerror();
      tried += (tried.empty() ? "" : ", ") + path.string() + " (" + (why ? why : "dlopen failed") + ")";
      continue;
    }
    TorchModule m;
    m.make = reinterpret_cast<MakeNetworkFunction>(dlsym(handle, kMakeNetworkSymbol));
    m.set_threads = reinterpret_cast<SetThreadsFunction>(dlsym(handle, kSetThreadsSymbol));
    if (m.make && m.set_threads) return m;
    tried += (tried.empty() ? "" : ", ") + path.string() + " (lacks the network's entry points)";
  }
  throw std::runtime_error("correspondence network: cannot load " + std::string(kTorchModuleFile) +
                           ", which holds the network (libtorch); tried " + tried +
                           ". Build it (target graft_torch) or set GRAFT_TORCH_MODULE to its path");
}

// Loaded once; a failed load throws and is tried again on the next call.
const TorchModule& torch_module() {
  static const TorchModule module = load_torch_module();
  return module;
}

}  // namespace

void set_torch_threads(int threads) { torch_module().set_threads(threads); }

Network::Network(const NetShape& shape, std::uint64_t seed) : impl_(std::make_unique<Impl>()) {
  expected_weight_shapes(shape);  // a shape no network has is refused before libtorch is loaded
  impl_->shape = shape;
  impl_->backend.reset(torch_module().make(&shape, seed));
}
Network::~Network() = default;
Network::Network(Network&&) noexcept = default;
Network& Network::operator=(Network&&) noexcept = default;

const NetShape& Network::shape() const { return impl_->shape; }

void Network::train(const std::vector<TrainSample>& samples, const TrainOptions& options,
                    const std::function<bool(const StepLoss&)>& on_step) {
  impl_->backend->train(samples, options, on_step);
}

Candidates Network::predict(const NetInput& input, int top_k) const { return impl_->backend->predict(input, top_k); }

std::vector<NamedTensor> Network::weights() const { return impl_->backend->weights(); }

void Network::set_weights(const std::vector<NamedTensor>& weights) { impl_->backend->set_weights(weights); }

std::vector<NamedTensor> Network::optimizer_state() const { return impl_->backend->optimizer_state(); }

void Network::set_optimizer_state(const std::vector<NamedTensor>& state) { impl_->backend->set_optimizer_state(state); }

}  // namespace graft::correspond
