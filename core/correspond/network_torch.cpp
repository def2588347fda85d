// The one translation unit that includes libtorch (slow to compile): the network of
// network.hpp, its training and its inference. It is built as the module libgraft_torch.so, which
// network.cpp loads the first time a network is made (network_backend.hpp says why).
#include <torch/torch.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <numeric>
#include <random>
#include <stdexcept>
#include <thread>

#include "core/correspond/network.hpp"
#include "core/correspond/network_backend.hpp"
#include "core/util/error.hpp"

namespace graft::correspond {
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
    if (!torch::GradMode::is_enabled()) return forward_by_rows(x, nbr);
    return forward_rows(x, nbr, x);
  }
  // The rows of `xi` (their neighbours `nbr`, indices into the whole of `x`).
  torch::Tensor forward_rows(const torch::Tensor& x, const torch::Tensor& nbr, const torch::Tensor& xi) {
    const auto n = nbr.size(0), k = nbr.size(1);
    const torch::Tensor xj = x.index_select(0, nbr.reshape({-1})).reshape({n, k, in_});
    const torch::Tensor q = torch::softmax(torch::matmul(xj - xi.unsqueeze(1), u) + c, -1);  // n x K x M
    const torch::Tensor z = torch::bmm(q.transpose(1, 2), xj);                               // n x M x in
    return torch::matmul(z.reshape({n, static_cast<std::int64_t>(kernels_) * in_}), weight) / static_cast<double>(k) +
           bias;
  }
  // Inference: the same rows' arithmetic in blocks of rows, so that the n x K x M and n x M x in
  // temporaries (130 MB for conv3 on 15.9k vertices) stay a few MB each: on this machine a fresh
  // large tensor costs more in page faults than its arithmetic.
  torch::Tensor forward_by_rows(const torch::Tensor& x, const torch::Tensor& nbr) {
    const std::int64_t n = nbr.size(0), block = 512;
    if (n <= block) return forward_rows(x, nbr, x);
    torch::Tensor out = torch::empty({n, out_}, x.options());
    for (std::int64_t r0 = 0; r0 < n; r0 += block) {
      const std::int64_t r1 = std::min(n, r0 + block);
      out.slice(0, r0, r1).copy_(forward_rows(x, nbr.slice(0, r0, r1), x.slice(0, r0, r1)));
    }
    return out;
  }
  int in_, out_, kernels_;
  torch::Tensor weight, u, c, bias;
};
TORCH_MODULE(FeaStConv);

// The graph of one resolution of a batch: the convolutions' neighbours and, below the input, the
// pooling pairs and the unpooling parents (indices offset per mesh, the meshes one graph).
struct LevelTensors {
  torch::Tensor nbr;            // n x (k + 1)
  torch::Tensor first, second;  // n each: the pooled pair, indices into the finer level
  torch::Tensor parent;         // finer n, indices into this level
};

struct TcNetImpl : torch::nn::Module {
  explicit TcNetImpl(const NetShape& s) : multi(s.architecture == Architecture::MultiScale) {
    const auto& w = s.widths;
    mlp0 = register_module("mlp0", torch::nn::Linear(s.input_dim, w[0]));
    conv1 = register_module("conv1", FeaStConv(w[0], w[1], s.kernels));
    conv2 = register_module("conv2", FeaStConv(w[1], w[2], s.kernels));
    conv3 = register_module("conv3", FeaStConv(w[2], w[3], s.kernels));
    if (!multi) {
      mlp_hidden = register_module("mlp4", torch::nn::Linear(w[3], w[4]));
      mlp_out = register_module("mlp5", torch::nn::Linear(w[4], s.reference_vertices));
      return;
    }
    conv4 = register_module("conv4", FeaStConv(w[3] + w[2], w[4], s.kernels));
    conv5 = register_module("conv5", FeaStConv(w[4] + w[1], w[5], s.kernels));
    mlp_hidden = register_module("mlp6", torch::nn::Linear(w[5], w[6]));
    mlp_out = register_module("mlp7", torch::nn::Linear(w[6], s.reference_vertices));
  }
  // Returns the logits and F, the features the Topo-Loss applies to (GConv(128) single scale, the
  // last up-sampling convolution multi-scale). `levels[0]` is the input's resolution.
  std::pair<torch::Tensor, torch::Tensor> forward(const torch::Tensor& x, const std::vector<LevelTensors>& levels) {
    const torch::Tensor f = features(x, levels);
    return {mlp_out(hidden(f)), f};
  }
  // The input of the last layer (MLP(256)'s output).
  torch::Tensor hidden(const torch::Tensor& f) { return torch::relu(mlp_hidden(f)); }
  // F (see forward()).
  torch::Tensor features(const torch::Tensor& x, const std::vector<LevelTensors>& levels) {
    torch::Tensor h = torch::relu(mlp0(x));
    if (!multi) {
      h = torch::relu(conv1(h, levels[0].nbr));
      h = torch::relu(conv2(h, levels[0].nbr));
      return torch::relu(conv3(h, levels[0].nbr));
    }
    auto pool = [](const torch::Tensor& t, const LevelTensors& l) {
      return torch::max(t.index_select(0, l.first), t.index_select(0, l.second));
    };
    auto unpool = [](const torch::Tensor& t, const LevelTensors& l) { return t.index_select(0, l.parent); };
    const torch::Tensor d0 = torch::relu(conv1(h, levels[0].nbr));
    const torch::Tensor d1 = torch::relu(conv2(pool(d0, levels[1]), levels[1].nbr));
    const torch::Tensor d2 = torch::relu(conv3(pool(d1, levels[2]), levels[2].nbr));
    const torch::Tensor u1 = torch::relu(conv4(torch::cat({unpool(d2, levels[2]), d1}, 1), levels[1].nbr));
    return torch::relu(conv5(torch::cat({unpool(u1, levels[1]), d0}, 1), levels[0].nbr));
  }
  bool multi;
  torch::nn::Linear mlp0{nullptr}, mlp_hidden{nullptr}, mlp_out{nullptr};
  FeaStConv conv1{nullptr}, conv2{nullptr}, conv3{nullptr}, conv4{nullptr}, conv5{nullptr};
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

torch::Tensor index_tensor(const std::vector<int>& v, std::int64_t base) {
  torch::Tensor t = torch::empty({static_cast<std::int64_t>(v.size())}, torch::kLong);
  auto a = t.accessor<std::int64_t, 1>();
  for (std::size_t i = 0; i < v.size(); ++i) a[static_cast<std::int64_t>(i)] = base + v[i];
  return t;
}

torch::Tensor pair_tensor(const std::vector<std::array<int, 2>>& v, std::int64_t base) {
  torch::Tensor t = torch::empty({static_cast<std::int64_t>(v.size()), 2}, torch::kLong);
  auto a = t.accessor<std::int64_t, 2>();
  for (std::size_t i = 0; i < v.size(); ++i)
    for (int j = 0; j < 2; ++j) a[static_cast<std::int64_t>(i)][j] = base + v[i][j];
  return t;
}

// The levels of one or more inputs, concatenated (each mesh's indices offset by the nodes before
// it at the same level).
std::vector<LevelTensors> level_tensors(const std::vector<const NetInput*>& inputs, bool multi) {
  const std::size_t count = multi ? 1 + kMultiScaleLevels : 1;
  for (const NetInput* in : inputs)
    if (multi && in->coarse.size() != static_cast<std::size_t>(kMultiScaleLevels))
      throw InputError("correspondence network: a multi-scale network needs " + std::to_string(kMultiScaleLevels) +
                       " coarser levels of its input, got " + std::to_string(in->coarse.size()));
  std::vector<LevelTensors> out(count);
  for (std::size_t l = 0; l < count; ++l) {
    std::vector<torch::Tensor> nbr, members, parent;
    std::int64_t base = 0, finer_base = 0;
    for (const NetInput* in : inputs) {
      const Neighbourhoods& nb = l == 0 ? in->neighbours : in->coarse[l - 1].neighbours;
      nbr.push_back(convolution_neighbours(nb, base));
      if (l > 0) {
        const NetLevel& lv = in->coarse[l - 1];
        members.push_back(pair_tensor(lv.members, finer_base));
        parent.push_back(index_tensor(lv.parent, base));
        finer_base += static_cast<std::int64_t>(lv.parent.size());
      }
      base += nb.rows;
    }
    out[l].nbr = torch::cat(nbr);
    if (l > 0) {
      const torch::Tensor m = torch::cat(members);
      out[l].first = m.select(1, 0).contiguous();
      out[l].second = m.select(1, 1).contiguous();
      out[l].parent = torch::cat(parent);
    }
  }
  return out;
}

struct Batch {
  torch::Tensor x, lle_index, lle_weight, target;
  std::vector<LevelTensors> levels;
};

Batch make_batch(const std::vector<const TrainSample*>& samples, bool multi) {
  std::vector<torch::Tensor> x, li, lw, tg;
  std::vector<const NetInput*> inputs;
  std::int64_t base = 0;
  for (const TrainSample* s : samples) {
    const NetInput& in = s->input;
    inputs.push_back(&in);
    x.push_back(feature_tensor(in.features));
    torch::Tensor idx = torch::empty({in.neighbours.rows, in.neighbours.k}, torch::kLong);
    auto a = idx.accessor<std::int64_t, 2>();
    for (int i = 0; i < in.neighbours.rows; ++i)
      for (int j = 0; j < in.neighbours.k; ++j) a[i][j] = base + in.neighbours.row(i)[j];
    li.push_back(idx);
    lw.push_back(
        torch::from_blob(const_cast<float*>(in.lle.data()), {in.neighbours.rows, in.neighbours.k}, torch::kFloat)
            .clone());
    tg.push_back(index_tensor(s->target, 0));
    base += in.neighbours.rows;
  }
  return {torch::cat(x), torch::cat(li), torch::cat(lw), torch::cat(tg), level_tensors(inputs, multi)};
}

std::string adam_state_key(const torch::Tensor& p) { return c10::guts::to_string(p.unsafeGetTensorImpl()); }

NamedTensor tensor_to_named(const std::string& name, const torch::Tensor& t) {
  const torch::Tensor c = t.detach().contiguous().to(torch::kFloat);
  NamedTensor nt;
  nt.name = name;
  nt.shape.assign(c.sizes().begin(), c.sizes().end());
  nt.data.assign(c.data_ptr<float>(), c.data_ptr<float>() + c.numel());
  return nt;
}

torch::Tensor named_to_tensor(const NamedTensor& nt) {
  return torch::from_blob(const_cast<float*>(nt.data.data()), nt.shape, torch::kFloat).clone();
}

// Installs `state` (optimizer_state()'s tensors) into a freshly made Adam over `net`.
void install_adam_state(torch::optim::Adam& adam, TcNet& net, const std::vector<NamedTensor>& state) {
  if (state.empty()) return;
  std::map<std::string, const NamedTensor*> by_name;
  for (const NamedTensor& t : state) by_name[t.name] = &t;
  std::size_t used = 0;
  for (const auto& item : net->named_parameters()) {
    const std::string base = "adam." + item.key() + ".";
    const auto step = by_name.find(base + "step");
    const auto m1 = by_name.find(base + "exp_avg");
    const auto m2 = by_name.find(base + "exp_avg_sq");
    const bool any = step != by_name.end() || m1 != by_name.end() || m2 != by_name.end();
    if (!any) continue;
    if (step == by_name.end() || m1 == by_name.end() || m2 == by_name.end())
      throw InputError("correspondence optimizer state: '" + item.key() + "' lacks its step or a moment");
    const std::vector<std::int64_t> want(item.value().sizes().begin(), item.value().sizes().end());
    if (step->second->data.size() != 1 || m1->second->shape != want || m2->second->shape != want ||
        static_cast<std::int64_t>(m1->second->data.size()) != item.value().numel() ||
        static_cast<std::int64_t>(m2->second->data.size()) != item.value().numel())
      throw InputError("correspondence optimizer state: '" + item.key() + "' has the wrong shape");
    auto ps = std::make_unique<torch::optim::AdamParamState>();
    ps->step(static_cast<std::int64_t>(step->second->data[0]));
    ps->exp_avg(named_to_tensor(*m1->second));
    ps->exp_avg_sq(named_to_tensor(*m2->second));
    adam.state()[adam_state_key(item.value())] = std::move(ps);
    used += 3;
  }
  if (used != state.size())
    throw InputError("correspondence optimizer state: " + std::to_string(state.size() - used) +
                     " tensors name no weight of the network");
}

class TorchNetwork final : public NetworkBackend {
 public:
  TorchNetwork(const NetShape& shape, std::uint64_t seed);
  void train(const std::vector<TrainSample>& samples, const TrainOptions& options,
             const std::function<bool(const StepLoss&)>& on_step) override;
  Candidates predict(const NetInput& input, int top_k) override;
  std::vector<NamedTensor> weights() const override;
  void set_weights(const std::vector<NamedTensor>& weights) override;
  std::vector<NamedTensor> optimizer_state() const override;
  void set_optimizer_state(const std::vector<NamedTensor>& state) override;

 private:
  NetShape shape_;
  TcNet net_{nullptr};
  // Kept across train() calls and restored from a checkpoint: Adam's step counts and moments.
  std::unique_ptr<torch::optim::Adam> adam_;
  std::vector<NamedTensor> pending_state_;  // set before the optimizer exists, applied on creation
};

TorchNetwork::TorchNetwork(const NetShape& shape, std::uint64_t seed) {
  const auto expected = expected_weight_shapes(shape);  // throws for a shape no network has
  torch::manual_seed(seed);
  shape_ = shape;
  net_ = TcNet(shape);
  const auto params = net_->named_parameters();
  bool same = params.size() == expected.size();
  for (std::size_t i = 0; same && i < params.size(); ++i) {
    const auto& p = params[i];
    same = p.key() == expected[i].first &&
           std::vector<std::int64_t>(p.value().sizes().begin(), p.value().sizes().end()) == expected[i].second;
  }
  if (!same) throw std::logic_error("correspondence network: expected_weight_shapes disagrees with the modules");
}

void TorchNetwork::train(const std::vector<TrainSample>& samples, const TrainOptions& o,
                         const std::function<bool(const StepLoss&)>& on_step) {
  if (samples.empty()) throw InputError("correspondence training: no training meshes");
  torch::manual_seed(o.seed + static_cast<std::uint64_t>(o.first_step));
  TcNet& net = net_;
  const bool multi = shape_.architecture == Architecture::MultiScale;
  net->train();
  if (!adam_) {
    adam_ = std::make_unique<torch::optim::Adam>(
        net->parameters(), torch::optim::AdamOptions(o.learning_rate).weight_decay(o.weight_decay));
    install_adam_state(*adam_, net, pending_state_);
    pending_state_.clear();
  }
  torch::optim::Adam& adam = *adam_;
  for (auto& group : adam.param_groups())
    static_cast<torch::optim::AdamOptions&>(group.options()).weight_decay(o.weight_decay);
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
    const Batch bt = make_batch(chosen, multi);
    auto [logits, f] = net->forward(bt.x, bt.levels);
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

std::vector<NamedTensor> TorchNetwork::optimizer_state() const {
  if (!adam_) return pending_state_;
  std::vector<NamedTensor> out;
  const auto& state = adam_->state();
  for (const auto& item : net_->named_parameters()) {
    const auto it = state.find(adam_state_key(item.value()));
    if (it == state.end()) continue;
    const auto& ps = static_cast<const torch::optim::AdamParamState&>(*it->second);
    NamedTensor step;
    step.name = "adam." + item.key() + ".step";
    step.shape = {1};
    step.data = {static_cast<float>(ps.step())};
    out.push_back(std::move(step));
    out.push_back(tensor_to_named("adam." + item.key() + ".exp_avg", ps.exp_avg()));
    out.push_back(tensor_to_named("adam." + item.key() + ".exp_avg_sq", ps.exp_avg_sq()));
  }
  return out;
}

void TorchNetwork::set_optimizer_state(const std::vector<NamedTensor>& state) {
  // Checked now against a throwaway optimizer, so that a bad checkpoint is refused when it is
  // loaded rather than at the first step.
  TcNet& net = net_;
  torch::optim::Adam probe(net->parameters(), torch::optim::AdamOptions(1e-3));
  install_adam_state(probe, net, state);
  if (adam_) {
    adam_->state().clear();
    install_adam_state(*adam_, net, state);
  } else {
    pending_state_ = state;
  }
}

// The last layer (rows x classes logits: 87M for 15.9k vertices onto a 5,450-vertex reference,
// 350 MB) is never held whole: it is computed a block of rows at a time, each block's softmax and
// top-k taken at once, as the same torch operations on the same rows as for the whole matrix.
Candidates TorchNetwork::predict(const NetInput& input, int top_k) {
  const c10::InferenceMode guard;
  TcNet& net = net_;
  net->eval();
  const torch::Tensor x = feature_tensor(input.features);
  const torch::Tensor h =
      net->hidden(net->features(x, level_tensors({&input}, shape_.architecture == Architecture::MultiScale)));
  const torch::Tensor& w = net->mlp_out->weight;  // classes x width
  const torch::Tensor& b = net->mlp_out->bias;
  const std::int64_t rows = h.size(0), classes = w.size(0);
  const int k = std::min<int>(top_k, static_cast<int>(classes));
  Candidates c;
  c.rows = static_cast<int>(rows);
  c.k = k;
  c.column.resize(static_cast<std::size_t>(c.rows) * k);
  c.prob.resize(c.column.size());
  // About 4 MB of logits a block: within the cache's reach, and large enough for the product.
  const std::int64_t block = std::max<std::int64_t>(64, (std::int64_t{1} << 20) / std::max<std::int64_t>(1, classes));
  const torch::Tensor wt = w.t();
  for (std::int64_t r0 = 0; r0 < rows; r0 += block) {
    const std::int64_t r1 = std::min(rows, r0 + block);
    // What torch's Linear computes for a 2-D input.
    const torch::Tensor logits = torch::addmm(b, h.slice(0, r0, r1), wt);
    const auto [values, indices] = torch::softmax(logits, 1).topk(k, 1, true, true);
    const torch::Tensor iv = indices.contiguous(), vv = values.contiguous();
    const std::int64_t* ip = iv.data_ptr<std::int64_t>();
    const float* vp = vv.data_ptr<float>();
    const std::size_t base = static_cast<std::size_t>(r0) * static_cast<std::size_t>(k);
    for (std::int64_t e = 0; e < (r1 - r0) * k; ++e) {
      c.column[base + static_cast<std::size_t>(e)] = static_cast<int>(ip[e]);
      c.prob[base + static_cast<std::size_t>(e)] = vp[e];
    }
  }
  return c;
}

std::vector<NamedTensor> TorchNetwork::weights() const {
  std::vector<NamedTensor> out;
  for (const auto& item : net_->named_parameters()) {
    const torch::Tensor t = item.value().detach().contiguous().to(torch::kFloat);
    NamedTensor nt;
    nt.name = item.key();
    nt.shape.assign(t.sizes().begin(), t.sizes().end());
    nt.data.assign(t.data_ptr<float>(), t.data_ptr<float>() + t.numel());
    out.push_back(std::move(nt));
  }
  return out;
}

void TorchNetwork::set_weights(const std::vector<NamedTensor>& weights) {
  torch::NoGradGuard guard;
  auto params = net_->named_parameters();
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

}  // namespace torch_detail
}  // namespace graft::correspond

// The module's entry points (network_backend.hpp), found by name.
extern "C" graft::correspond::NetworkBackend* graft_torch_make_network(const graft::correspond::NetShape* shape,
                                                                       std::uint64_t seed) {
  return new graft::correspond::torch_detail::TorchNetwork(*shape, seed);
}

extern "C" void graft_torch_set_threads(int threads) {
  torch::set_num_threads(threads > 0 ? threads : std::max(1, static_cast<int>(std::thread::hardware_concurrency())));
}
