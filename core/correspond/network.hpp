#pragma once
// The correspondence network of TC-NET (Lian et al. 2022, "Topology Constrained Shape
// Correspondence", Sec. 3.5, single scale): MLP(8) - GConv(32) - GConv(64) - GConv(128) -
// MLP(256) - MLP(N), every layer but the last followed by a ReLU, N the reference's vertex count,
// each vertex classified onto the reference's vertices. GConv is the FeaStNet graph convolution
// (Verma et al. 2018, "FeaStNet: Feature-Steered Graph Convolutions for 3D Shape Analysis"):
//   y_i = b + 1/|N_i| sum_{j in N_i} sum_m q_m(x_i, x_j) W_m x_j,
//   q_m(x_i, x_j) = softmax_m(u_m . (x_j - x_i) + c_m),
// over the vertex and its neighbours. The loss is cross-entropy plus lambda times the Topo-Loss
// of Eq. 3 on GConv(128)'s output F: 1/(N d) sum_i |F_i - sum_j W_ij F_j|^2 with the input's LLE
// weights W (graph.hpp).
//
// The multi-scale variant (Sec. 3.5 and Fig. 2, after FeaStNet's): MLP(16) - GConv(32) - pool -
// GConv(64) - pool - GConv(128) - unpool - GConv(64) - unpool - GConv(32) - MLP(256) - MLP(N),
// each unpooled layer concatenated with the layer of the same resolution on the way down before
// its convolution; pooling is the max over a Graclus pair (graph.hpp), unpooling copies a
// cluster's feature to its members, and the Topo-Loss applies to the last convolution, the last
// up-sampling layer as in Sec. 4.2.
//
// This header keeps libtorch out of everything that includes it: the network lives behind a
// pointer, its weights cross the boundary as plain float arrays, and its code is in the module
// libgraft_torch.so, loaded when the first network is made (network_backend.hpp); a missing module
// is a std::runtime_error naming where it was looked for.
#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "core/correspond/assignment.hpp"
#include "core/correspond/graph.hpp"

namespace graft::correspond {

enum class Architecture { SingleScale, MultiScale };
const char* to_string(Architecture architecture);
Architecture parse_architecture(const std::string& name);  // "single" | "multi"; throws InputError

struct NetShape {
  Architecture architecture = Architecture::SingleScale;
  int input_dim = 3;                             // per-vertex input features
  int reference_vertices = 0;                    // N, the classes
  int kernels = 32;                              // M, the FeaStNet weight matrices per convolution (the paper's 32)
  std::vector<int> widths{8, 32, 64, 128, 256};  // MLP, GConv x3, MLP: the paper's single scale
};
// The multi-scale layer widths: MLP, GConv down x3, GConv up x2, MLP.
std::vector<int> multi_scale_widths();
// Graclus levels below the input of the multi-scale network.
inline constexpr int kMultiScaleLevels = 2;

// The weight tensors a network of `shape` has, by name and shape, in the order weights() lists
// them. Throws InputError for a shape no network is built with (widths of the wrong count or out
// of range), so that a model file cannot make the constructor allocate what it likes.
std::vector<std::pair<std::string, std::vector<std::int64_t>>> expected_weight_shapes(const NetShape& shape);

// One weight tensor, by name, row-major.
struct NamedTensor {
  std::string name;
  std::vector<std::int64_t> shape;
  std::vector<float> data;
};

// A coarser level of the multi-scale network's input.
struct NetLevel {
  std::vector<std::array<int, 2>> members;  // per node, the finer level's nodes pooled into it
  std::vector<int> parent;                  // per finer node, its node here
  Neighbourhoods neighbours;                // the convolutions' neighbours at this level
};

// What the network sees of one mesh.
struct NetInput {
  Eigen::MatrixXf features;      // vertices x input_dim
  Neighbourhoods neighbours;     // the graph convolutions' neighbours (the vertex itself is added)
  std::vector<float> lle;        // LLE weights over `neighbours` (for the Topo-Loss)
  std::vector<NetLevel> coarse;  // multi scale: kMultiScaleLevels levels, finest first; else empty
};

struct TrainSample {
  NetInput input;
  std::vector<int> target;  // per vertex, its reference vertex (-1: no ground truth, ignored)
};

struct TrainOptions {
  int steps = 2000;             // optimizer steps
  int batch = 2;                // meshes per step (the paper's batch size)
  double learning_rate = 1e-2;  // Adam's initial rate (the paper's)
  int decay_every = 30000;      // the rate is divided by 10 every this many steps (the paper's)
  double weight_decay = 1e-5;   // the paper's L2 factor
  double topo_lambda = 1e-3;    // 0 turns the Topo-Loss off
  std::uint64_t seed = 1;       // initial weights and the order of the meshes
  int first_step = 0;           // > 0 when resuming from a checkpoint
};

struct StepLoss {
  int step = 0;
  double classification = 0;  // cross-entropy, mean over the batch's vertices
  double topo = 0;            // Eq. 3, before lambda
  double accuracy = 0;        // share of the batch's vertices whose argmax is their target
};

// Sets libtorch's intra-op threads (it starts with one here). 0: the machine's cores. Loads the
// module.
void set_torch_threads(int threads);

class Network {
 public:
  Network(const NetShape& shape, std::uint64_t seed);
  ~Network();
  Network(Network&&) noexcept;
  Network& operator=(Network&&) noexcept;

  const NetShape& shape() const;

  // Adam on the samples, calling `on_step` after every step (return false to stop early).
  void train(const std::vector<TrainSample>& samples, const TrainOptions& options,
             const std::function<bool(const StepLoss&)>& on_step);

  // The top_k most probable reference vertices of every vertex (softmax of the last layer).
  Candidates predict(const NetInput& input, int top_k) const;

  std::vector<NamedTensor> weights() const;
  // Throws InputError if a name is missing or a shape differs.
  void set_weights(const std::vector<NamedTensor>& weights);

  // Adam's state after train() (per weight tensor its step count and both moments, named
  // "adam.<weight>.step|exp_avg|exp_avg_sq"); empty before any training. A later train() on this
  // network continues with it, so a run resumed from a checkpoint takes the steps an
  // uninterrupted one would.
  std::vector<NamedTensor> optimizer_state() const;
  // Throws InputError if a tensor is unknown or of the wrong shape.
  void set_optimizer_state(const std::vector<NamedTensor>& state);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace graft::correspond
