// The one translation unit that includes libtorch (about 20 s to compile): the network of
// network.hpp, its training and its inference.
#include <torch/torch.h>

#include <algorithm>
#include <cmath>
#include <numeric>
#include <random>

#include "core/correspond/network.hpp"
#include "core/util/error.hpp"

namespace graft::correspond {
// A named namespace, not an anonymous one: Network::Impl (declared in the header) holds a TcNet,
// and GCC refuses a member whose type has internal linkage when a unity batch includes this file.
namespace torch_detail {

// FeaStNet's feature-steered convolution (Verma et al. 2018, Eq. 3-4), over fixed-size
// neighbourhoods (the vertex and its k nearest), so every step is a dense batched product.
struct FeaStConvImpl : torch::nn::Module {
  FeaStConvImpl(int in, int out, int kernels) : in_(in), out_(out), kernels_(kernels) {
    weight = register_parameter("weight",
                                torch::randn({static_cast<std::int64_t>(kernels) * in, out}) * std::sqrt(2.0 / in));
    u = register_parameter("u", torch::randn({in, kernels}) / std::sqrt(static_cast<double>(in)));
    c = register_parameter("c", torch::zeros({kernels}));
    bias = register_parameter("bias", torch::zeros({out}));
  }
  // x: n x in; nbr: n x K (the vertex first, then its neighbours).
  torch::Tensor forward(const torch::Tensor& x, const torch::Tensor& nbr) {
    const auto n = x.size(0), k = nbr.size(1);
    const torch::Tensor xj = x.index_select(0, nbr.reshape({-1})).reshape({n, k, in_});
    const torch::Tensor q = torch::softmax(torch::matmul(xj - x.unsqueeze(1), u) + c, -1);  // n x K x M
    const torch::Tensor z = torch::bmm(q.transpose(1, 2), xj);                              // n x M x in
    return torch::matmul(z.reshape({n, static_cast<std::int64_t>(kernels_) * in_}), weight) / static_cast<double>(k) +
           bias;
  }
  int in_, out_, kernels_;
  torch::Tensor weight, u, c, bias;
};
TORCH_MODULE(FeaStConv);

struct TcNetImpl : torch::nn::Module {
  explicit TcNetImpl(const NetShape& s) {
    const auto& w = s.widths;
    mlp0 = register_module("mlp0", torch::nn::Linear(s.input_dim, w[0]));
    conv1 = register_module("conv1", FeaStConv(w[0], w[1], s.kernels));
    conv2 = register_module("conv2", FeaStConv(w[1], w[2], s.kernels));
    conv3 = register_module("conv3", FeaStConv(w[2], w[3], s.kernels));
    mlp4 = register_module("mlp4", torch::nn::Linear(w[3], w[4]));
    mlp5 = register_module("mlp5", torch::nn::Linear(w[4], s.reference_vertices));
  }
  // Returns the logits and F, GConv(128)'s output, where the Topo-Loss applies.
  std::pair<torch::Tensor, torch::Tensor> forward(const torch::Tensor& x, const torch::Tensor& nbr) {
    torch::Tensor h = torch::relu(mlp0(x));
    h = torch::relu(conv1(h, nbr));
    h = torch::relu(conv2(h, nbr));
    const torch::Tensor f = torch::relu(conv3(h, nbr));
    h = torch::relu(mlp4(f));
    return {mlp5(h), f};
  }
  torch::nn::Linear mlp0{nullptr}, mlp4{nullptr}, mlp5{nullptr};
  FeaStConv conv1{nullptr}, conv2{nullptr}, conv3{nullptr};
};
TORCH_MODULE(TcNet);

// The vertex itself, then its neighbours, offset by `base` (meshes of a batch are one graph).
torch::Tensor convolution_neighbours(const Neighbourhoods& nb, std::int64_t base) {
  torch::Tensor t = torch::empty({nb.rows, nb.k + 1}, torch::kLong);
  auto a = t.accessor<std::int64_t, 2>();
  for (int i = 0; i < nb.rows; ++i) {
    a[i][0] = base + i;
    for (int j = 0; j < nb.k; ++j) a[i][j + 1] = base + nb.row(i)[j];
  }
  return t;
}

torch::Tensor feature_tensor(const Eigen::MatrixXf& f) {
  torch::Tensor t = torch::empty({f.rows(), f.cols()}, torch::kFloat);
  auto a = t.accessor<float, 2>();
  for (int i = 0; i < f.rows(); ++i)
    for (int j = 0; j < f.cols(); ++j) a[i][j] = f(i, j);
  return t;
}

struct Batch {
  torch::Tensor x, nbr, lle_index, lle_weight, target;
};

Batch make_batch(const std::vector<const TrainSample*>& samples) {
  std::vector<torch::Tensor> x, nbr, li, lw, tg;
  std::int64_t base = 0;
  for (const TrainSample* s : samples) {
    const NetInput& in = s->input;
    x.push_back(feature_tensor(in.features));
    nbr.push_back(convolution_neighbours(in.neighbours, base));
    torch::Tensor idx = torch::empty({in.neighbours.rows, in.neighbours.k}, torch::kLong);
    auto a = idx.accessor<std::int64_t, 2>();
    for (int i = 0; i < in.neighbours.rows; ++i)
      for (int j = 0; j < in.neighbours.k; ++j) a[i][j] = base + in.neighbours.row(i)[j];
    li.push_back(idx);
    lw.push_back(
        torch::from_blob(const_cast<float*>(in.lle.data()), {in.neighbours.rows, in.neighbours.k}, torch::kFloat)
            .clone());
    torch::Tensor t = torch::empty({static_cast<std::int64_t>(s->target.size())}, torch::kLong);
    for (std::size_t i = 0; i < s->target.size(); ++i) t[static_cast<std::int64_t>(i)] = s->target[i];
    tg.push_back(t);
    base += in.neighbours.rows;
  }
  return {torch::cat(x), torch::cat(nbr), torch::cat(li), torch::cat(lw), torch::cat(tg)};
}

}  // namespace torch_detail

using namespace torch_detail;

struct Network::Impl {
  NetShape shape;
  TcNet net{nullptr};
};

void set_torch_threads(int threads) {
  torch::set_num_threads(threads > 0 ? threads : std::max(1, static_cast<int>(std::thread::hardware_concurrency())));
}

Network::Network(const NetShape& shape, std::uint64_t seed) : impl_(std::make_unique<Impl>()) {
  if (shape.reference_vertices < 1 || shape.input_dim < 1 || shape.widths.size() != 5)
    throw InputError("correspondence network: bad shape (input " + std::to_string(shape.input_dim) + ", classes " +
                     std::to_string(shape.reference_vertices) + ")");
  torch::manual_seed(seed);
  impl_->shape = shape;
  impl_->net = TcNet(shape);
}
Network::~Network() = default;
Network::Network(Network&&) noexcept = default;
Network& Network::operator=(Network&&) noexcept = default;

const NetShape& Network::shape() const { return impl_->shape; }

void Network::train(const std::vector<TrainSample>& samples, const TrainOptions& o,
                    const std::function<bool(const StepLoss&)>& on_step) {
  if (samples.empty()) throw InputError("correspondence training: no training meshes");
  torch::manual_seed(o.seed + static_cast<std::uint64_t>(o.first_step));
  TcNet& net = impl_->net;
  net->train();
  torch::optim::Adam adam(net->parameters(), torch::optim::AdamOptions(o.learning_rate).weight_decay(o.weight_decay));
  // The order of the meshes: a fresh permutation per pass, from the seed alone, so that a resumed
  // run sees the same sequence as an uninterrupted one.
  std::mt19937_64 rng(o.seed);
  std::vector<int> order;
  std::size_t next = 0;
  auto draw = [&] {
    if (next == order.size()) {
      order.resize(samples.size());
      std::iota(order.begin(), order.end(), 0);
      std::shuffle(order.begin(), order.end(), rng);
      next = 0;
    }
    return order[next++];
  };
  const int batch = std::max(1, std::min<int>(o.batch, static_cast<int>(samples.size())));
  for (int s = 0; s < o.first_step * batch; ++s) draw();
  for (int step = o.first_step; step < o.steps; ++step) {
    const double lr = o.learning_rate * std::pow(0.1, step / std::max(1, o.decay_every));
    for (auto& group : adam.param_groups()) static_cast<torch::optim::AdamOptions&>(group.options()).lr(lr);
    std::vector<const TrainSample*> chosen;
    for (int b = 0; b < batch; ++b) chosen.push_back(&samples[draw()]);
    const Batch bt = make_batch(chosen);
    auto [logits, f] = net->forward(bt.x, bt.nbr);
    const torch::Tensor cls = torch::nn::functional::cross_entropy(
        logits, bt.target, torch::nn::functional::CrossEntropyFuncOptions().ignore_index(-1));
    const auto n = f.size(0), d = f.size(1), k = bt.lle_index.size(1);
    const torch::Tensor rec =
        (f.index_select(0, bt.lle_index.reshape({-1})).reshape({n, k, d}) * bt.lle_weight.unsqueeze(-1)).sum(1);
    const torch::Tensor topo = (f - rec).pow(2).mean();
    torch::Tensor loss = cls;
    if (o.topo_lambda > 0) loss = loss + o.topo_lambda * topo;
    adam.zero_grad();
    loss.backward();
    adam.step();
    StepLoss sl;
    sl.step = step + 1;
    sl.classification = cls.item<double>();
    sl.topo = topo.item<double>();
    {
      torch::NoGradGuard guard;
      const torch::Tensor valid = bt.target.ge(0);
      const torch::Tensor hit = logits.argmax(1).eq(bt.target).logical_and(valid);
      sl.accuracy = hit.sum().item<double>() / std::max<double>(1.0, valid.sum().item<double>());
    }
    if (on_step && !on_step(sl)) break;
  }
}

Candidates Network::predict(const NetInput& input, int top_k) const {
  torch::NoGradGuard guard;
  TcNet& net = impl_->net;
  net->eval();
  const torch::Tensor x = feature_tensor(input.features);
  const torch::Tensor nbr = convolution_neighbours(input.neighbours, 0);
  const torch::Tensor logits = net->forward(x, nbr).first;
  const int k = std::min<int>(top_k, static_cast<int>(logits.size(1)));
  const auto [values, indices] = torch::softmax(logits, 1).topk(k, 1, true, true);
  Candidates c;
  c.rows = static_cast<int>(logits.size(0));
  c.k = k;
  c.column.resize(static_cast<std::size_t>(c.rows) * k);
  c.prob.resize(c.column.size());
  const torch::Tensor iv = indices.contiguous(), vv = values.contiguous();
  const std::int64_t* ip = iv.data_ptr<std::int64_t>();
  const float* vp = vv.data_ptr<float>();
  for (std::size_t e = 0; e < c.column.size(); ++e) {
    c.column[e] = static_cast<int>(ip[e]);
    c.prob[e] = vp[e];
  }
  return c;
}

std::vector<NamedTensor> Network::weights() const {
  std::vector<NamedTensor> out;
  for (const auto& item : impl_->net->named_parameters()) {
    const torch::Tensor t = item.value().detach().contiguous().to(torch::kFloat);
    NamedTensor nt;
    nt.name = item.key();
    nt.shape.assign(t.sizes().begin(), t.sizes().end());
    nt.data.assign(t.data_ptr<float>(), t.data_ptr<float>() + t.numel());
    out.push_back(std::move(nt));
  }
  return out;
}

void Network::set_weights(const std::vector<NamedTensor>& weights) {
  torch::NoGradGuard guard;
  auto params = impl_->net->named_parameters();
  if (weights.size() != params.size())
    throw InputError("correspondence model: " + std::to_string(weights.size()) + " weight tensors, the network has " +
                     std::to_string(params.size()));
  for (const NamedTensor& w : weights) {
    torch::Tensor* p = params.find(w.name);
    if (!p) throw InputError("correspondence model: unknown weight tensor '" + w.name + "'");
    const std::vector<std::int64_t> want(p->sizes().begin(), p->sizes().end());
    if (want != w.shape || static_cast<std::int64_t>(w.data.size()) != p->numel())
      throw InputError("correspondence model: weight tensor '" + w.name + "' has the wrong shape");
    p->copy_(torch::from_blob(const_cast<float*>(w.data.data()), w.shape, torch::kFloat));
  }
}

}  // namespace graft::correspond
