#include <cstring>
#include <fstream>
#include <sstream>

#include "core/correspond/model.hpp"
#include "core/util/atomic_file.hpp"
#include "core/util/error.hpp"

namespace graft::correspond {

std::uint64_t fnv1a64(const void* data, std::size_t size, std::uint64_t hash) {
  const auto* p = static_cast<const unsigned char*>(data);
  for (std::size_t i = 0; i < size; ++i) {
    hash ^= p[i];
    hash *= 1099511628211ull;
  }
  return hash;
}

namespace {

template <typename T>
void append_pod_model(std::string& out, const T& v) {
  out.append(reinterpret_cast<const char*>(&v), sizeof(T));
}

}  // namespace

void save_correspond_model(const CorrespondModel& m, const fs::path& path) {
  nlohmann::json h;
  h["network"] = {{"architecture", to_string(m.shape.architecture)},
                  {"input_dim", m.shape.input_dim},
                  {"reference_vertices", m.shape.reference_vertices},
                  {"kernels", m.shape.kernels},
                  {"widths", m.shape.widths}};
  h["features"] = to_string(m.features);
  h["label_names"] = m.label_names;
  h["neighbours"] = m.neighbours;
  nlohmann::json verts = nlohmann::json::array(), faces = nlohmann::json::array();
  for (const Vec3& p : m.reference.vertices) verts.push_back({p.x(), p.y(), p.z()});
  for (const Tri& t : m.reference.faces) faces.push_back({t[0], t[1], t[2]});
  h["reference"] = {{"name", m.reference_name}, {"vertices", verts}, {"faces", faces}};
  h["training"] = m.training;
  nlohmann::json tensors = nlohmann::json::array();
  for (const NamedTensor& t : m.weights) tensors.push_back({{"name", t.name}, {"shape", t.shape}});
  h["tensors"] = tensors;
  nlohmann::json optimizer = nlohmann::json::array();
  for (const NamedTensor& t : m.optimizer) optimizer.push_back({{"name", t.name}, {"shape", t.shape}});
  h["optimizer_tensors"] = optimizer;
  const std::string header = h.dump();

  std::string bytes(kCorrespondModelMagic, 8);
  append_pod_model(bytes, kCorrespondModelVersion);
  append_pod_model(bytes, static_cast<std::uint64_t>(header.size()));
  bytes += header;
  for (const NamedTensor& t : m.weights) bytes.append(reinterpret_cast<const char*>(t.data.data()), t.data.size() * 4);
  for (const NamedTensor& t : m.optimizer)
    bytes.append(reinterpret_cast<const char*>(t.data.data()), t.data.size() * 4);
  append_pod_model(bytes, fnv1a64(bytes.data(), bytes.size()));
  write_file_atomically(
      path, [&](std::ostream& os) { os.write(bytes.data(), static_cast<std::streamsize>(bytes.size())); }, true);
}

CorrespondModel load_correspond_model(const fs::path& path) {
  const std::string where = path.string();
  if (!fs::is_regular_file(path)) throw InputError(where + ": not a correspondence model file (no such file)");
  std::ifstream in(path, std::ios::binary);
  std::ostringstream ss;
  ss << in.rdbuf();
  const std::string bytes = ss.str();
  if (bytes.size() < 8 || std::memcmp(bytes.data(), kCorrespondModelMagic, 8) != 0)
    throw InputError(where + ": not a correspondence model (no GRAFTCOR signature)");
  if (bytes.size() < 8 + 4 + 8 + 8) throw InputError(where + ": truncated correspondence model");
  std::uint32_t version;
  std::memcpy(&version, bytes.data() + 8, 4);
  if (version < 1 || version > kCorrespondModelVersion)
    throw InputError(where + ": correspondence model version " + std::to_string(version) +
                     ", this build reads versions 1 to " + std::to_string(kCorrespondModelVersion));
  std::uint64_t header_size;
  std::memcpy(&header_size, bytes.data() + 12, 8);
  if (header_size > bytes.size() - 28) throw InputError(where + ": truncated correspondence model (header)");
  std::uint64_t stored;
  std::memcpy(&stored, bytes.data() + bytes.size() - 8, 8);
  // The checksum is checked before the header is trusted, so a truncated or damaged file is
  // named as such rather than by whatever its damage makes the header say.
  if (fnv1a64(bytes.data(), bytes.size() - 8) != stored)
    throw InputError(where + ": correspondence model checksum mismatch (truncated or corrupt)");
  CorrespondModel m;
  try {
    const nlohmann::json h = nlohmann::json::parse(bytes.substr(20, header_size));
    const auto& n = h.at("network");
    // Version 1 had only the single-scale network and wrote no architecture.
    if (version >= 2) m.shape.architecture = parse_architecture(n.at("architecture").get<std::string>());
    m.shape.input_dim = n.at("input_dim").get<int>();
    m.shape.reference_vertices = n.at("reference_vertices").get<int>();
    m.shape.kernels = n.at("kernels").get<int>();
    m.shape.widths = n.at("widths").get<std::vector<int>>();
    m.features = parse_feature_kind(h.at("features").get<std::string>());
    m.label_names = h.at("label_names").get<std::vector<std::string>>();
    m.neighbours = h.at("neighbours").get<int>();
    if (m.neighbours < 1 || m.neighbours > 64)
      throw InputError(where + ": correspondence model has " + std::to_string(m.neighbours) + " neighbours (1 to 64)");
    if (m.features == FeatureKind::Labels && m.label_names.empty())
      throw InputError(where + ": correspondence model has label-distance features but no label names");
    const auto& r = h.at("reference");
    m.reference_name = r.at("name").get<std::string>();
    for (const auto& p : r.at("vertices"))
      m.reference.vertices.emplace_back(p.at(0).get<double>(), p.at(1).get<double>(), p.at(2).get<double>());
    for (const auto& t : r.at("faces"))
      m.reference.faces.push_back({t.at(0).get<int>(), t.at(1).get<int>(), t.at(2).get<int>()});
    m.training = h.value("training", nlohmann::json::object());
    std::size_t offset = 20 + header_size;
    auto read_tensors = [&](const nlohmann::json& list, std::vector<NamedTensor>& into) {
      for (const auto& t : list) {
        NamedTensor nt;
        nt.name = t.at("name").get<std::string>();
        nt.shape = t.at("shape").get<std::vector<std::int64_t>>();
        const std::uint64_t left = (bytes.size() - 8 - offset) / 4;
        std::uint64_t count = 1;
        for (auto s : nt.shape) {
          // No network has an empty tensor: a zero dimension is damage, as is a huge one.
          if (s < 1 || s > (1 << 26))
            throw InputError(where + ": correspondence model tensor '" + nt.name + "' has a bad shape");
          // Checked per dimension, so that the product cannot overflow past the file's size.
          count *= static_cast<std::uint64_t>(s);
          if (count > left)
            throw InputError(where + ": correspondence model tensor '" + nt.name + "' runs past the end of the file");
        }
        nt.data.resize(count);
        std::memcpy(nt.data.data(), bytes.data() + offset, count * 4);
        offset += count * 4;
        into.push_back(std::move(nt));
      }
    };
    read_tensors(h.at("tensors"), m.weights);
    if (version >= 2) read_tensors(h.at("optimizer_tensors"), m.optimizer);
    if (offset != bytes.size() - 8) throw InputError(where + ": correspondence model has bytes after its weights");
  } catch (const nlohmann::json::exception&) {
    throw InputError(where + ": correspondence model header is not the expected JSON");
  }
  std::vector<std::pair<std::string, std::vector<std::int64_t>>> expected;
  try {
    expected = expected_weight_shapes(m.shape);
  } catch (const InputError& e) {
    throw InputError(where + ": " + e.what());
  }
  bool same = expected.size() == m.weights.size();
  for (std::size_t i = 0; same && i < expected.size(); ++i)
    same = expected[i].first == m.weights[i].name && expected[i].second == m.weights[i].shape;
  if (!same)
    throw InputError(where + ": correspondence model weight tensors do not match its " +
                     to_string(m.shape.architecture) + "-scale network (" + std::to_string(m.weights.size()) +
                     " tensors, the network has " + std::to_string(expected.size()) + ")");
  const int nr = m.reference.num_vertices();
  if (nr != m.shape.reference_vertices || nr == 0)
    throw InputError(where + ": correspondence model reference has " + std::to_string(nr) + " vertices, its network " +
                     std::to_string(m.shape.reference_vertices) + " classes");
  for (const Tri& t : m.reference.faces)
    for (int v : t)
      if (v < 0 || v >= nr) throw InputError(where + ": correspondence model reference face index out of range");
  return m;
}

}  // namespace graft::correspond
