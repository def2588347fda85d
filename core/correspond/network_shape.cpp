// The network's shape without libtorch: what a model file may ask for, and the weight tensors
// that shape has (network_torch.cpp registers them in this order and these names).
#include "core/correspond/network.hpp"
#include "core/util/error.hpp"

namespace graft::correspond {

const char* to_string(Architecture a) { return a == Architecture::MultiScale ? "multi" : "single"; }

Architecture parse_architecture(const std::string& name) {
  if (name == "single") return Architecture::SingleScale;
  if (name == "multi") return Architecture::MultiScale;
  throw InputError("unknown network architecture '" + name + "' (single or multi)");
}

std::vector<int> multi_scale_widths() { return {16, 32, 64, 128, 64, 32, 256}; }

std::vector<std::pair<std::string, std::vector<std::int64_t>>> expected_weight_shapes(const NetShape& s) {
  const bool multi = s.architecture == Architecture::MultiScale;
  const std::size_t count = multi ? 7 : 5;
  // Bounds far above any network trained here, low enough that a crafted header cannot make the
  // constructor allocate gigabytes before the weights are checked against the file.
  auto in_range = [](long v, long hi) { return v >= 1 && v <= hi; };
  bool ok = s.widths.size() == count && in_range(s.input_dim, 4096) && in_range(s.kernels, 256) &&
            in_range(s.reference_vertices, 1 << 22);
  for (int w : s.widths) ok = ok && in_range(w, 4096);
  if (!ok)
    throw InputError(std::string("correspondence network: bad shape (") + to_string(s.architecture) + " scale, input " +
                     std::to_string(s.input_dim) + ", classes " + std::to_string(s.reference_vertices) + ", kernels " +
                     std::to_string(s.kernels) + ", " + std::to_string(s.widths.size()) + " widths)");
  std::vector<std::pair<std::string, std::vector<std::int64_t>>> out;
  auto linear = [&](const std::string& name, std::int64_t in, std::int64_t o) {
    out.push_back({name + ".weight", {o, in}});
    out.push_back({name + ".bias", {o}});
  };
  const std::int64_t m = s.kernels;
  auto conv = [&](const std::string& name, std::int64_t in, std::int64_t o) {
    out.push_back({name + ".weight", {m * in, o}});
    out.push_back({name + ".u", {in, m}});
    out.push_back({name + ".c", {m}});
    out.push_back({name + ".bias", {o}});
  };
  const auto& w = s.widths;
  linear("mlp0", s.input_dim, w[0]);
  conv("conv1", w[0], w[1]);
  conv("conv2", w[1], w[2]);
  conv("conv3", w[2], w[3]);
  if (!multi) {
    linear("mlp4", w[3], w[4]);
    linear("mlp5", w[4], s.reference_vertices);
    return out;
  }
  conv("conv4", w[3] + w[2], w[4]);
  conv("conv5", w[4] + w[1], w[5]);
  linear("mlp6", w[5], w[6]);
  linear("mlp7", w[6], s.reference_vertices);
  return out;
}

}  // namespace graft::correspond
