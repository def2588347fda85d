#include "core/label/model_file.hpp"

#include <limits>
#include <string>
#include <vector>

#include "core/label/context.hpp"
#include "core/util/atomic_file.hpp"
#include "core/util/error.hpp"
#include "core/util/json_fields.hpp"
#include "core/util/read_file.hpp"
#include "core/util/text.hpp"

namespace graft::label {
namespace {

nlohmann::json stumps_json(const GentleBoost& c) {
  nlohmann::json stumps = nlohmann::json::array();
  for (const Stump& s : c.stumps()) stumps.push_back({s.feature, s.threshold, s.left, s.right});
  return stumps;
}

nlohmann::json to_json(const FeatureOptions& f) {
  return {{"scales", f.scales},     {"geodesic_sources", f.geodesic_sources},
          {"sdf_rays", f.sdf_rays}, {"sdf_cone_degrees", f.sdf_cone_degrees},
          {"symmetry", f.symmetry}, {"spin", f.spin}};
}

}  // namespace

void save_model(const Model& m, const fs::path& path) {
  nlohmann::json j;
  j["format"] = kModelFormat;
  j["version"] = kModelVersion;
  j["labels"] = m.labels;
  j["features"] = to_json(m.features);
  j["feature_names"] = feature_names(m.features);
  j["boost"] = {{"rounds", m.boost.rounds}, {"bins", m.boost.bins}};
  j["energy"] = {{"lambda", m.params.lambda}, {"mu", m.params.mu}, {"nu", m.params.nu}};
  nlohmann::json compat = nlohmann::json::array();
  for (int a = 0; a < m.compat.rows(); ++a) {
    std::vector<double> row(m.compat.cols());
    for (int b = 0; b < m.compat.cols(); ++b) row[b] = m.compat(a, b);
    compat.push_back(row);
  }
  j["compat"] = compat;
  nlohmann::json cls = nlohmann::json::array();
  for (const auto& c : m.classifiers) cls.push_back(stumps_json(c));
  j["classifiers"] = cls;
  if (m.stage1.empty()) {
    j["context"] = nullptr;
  } else {
    nlohmann::json first = nlohmann::json::array();
    for (const auto& c : m.stage1) first.push_back(stumps_json(c));
    j["context"] = {{"stage1", first}, {"names", context_names(m.labels)}};
  }
  // The feature pairing (null when it could not be trained: fewer than two training meshes).
  const AssignmentModel& a = m.assignment;
  if (a.trained) {
    nlohmann::json desc = nlohmann::json::array();
    for (const Descriptor& d : a.descriptors) desc.push_back({d.name, d.begin, d.end});
    j["assignment"] = {{"descriptors", desc},
                       {"scale", a.scale},
                       {"candidates", a.options.candidates},
                       {"keep", a.options.keep},
                       {"max_faces", a.options.max_faces},
                       {"classifier", stumps_json(a.classifier)}};
  } else {
    j["assignment"] = nullptr;
  }
  j["info"] = m.info;
  write_text_atomically(path, j.dump() + "\n");
}

namespace {

// Every number of a model file is checked against the range training can produce (or that
// labeling can afford) before it sizes anything: a hostile `sdf_rays` of 10^8 would otherwise
// allocate gigabytes, a negative `bins` or `geodesic_sources` run on with nonsense.
namespace jf = json_fields;

std::vector<std::string> label_list(const nlohmann::json& v, const std::string& name) {
  std::vector<std::string> out;
  for (const auto& x : jf::array(v, name)) {
    const std::string n = jf::text(x, name + "[" + std::to_string(out.size()) + "]");
    if (n.empty() || !is_printable_utf8(n)) {
      throw InputError(name + "[" + std::to_string(out.size()) + "] = '" + quote_excerpt(n) +
                       "' is not a label name (empty, or not printable UTF-8)");
    }
    out.push_back(n);
  }
  return out;
}

float stump_value(const nlohmann::json& v, const std::string& name) {
  return static_cast<float>(jf::number(v, name, -std::numeric_limits<float>::max(), std::numeric_limits<float>::max()));
}

GentleBoost checked_stumps(const nlohmann::json& c, int features, const std::string& name) {
  std::vector<Stump> stumps;
  for (const auto& s : jf::array(c, name)) {
    const std::string at = name + "[" + std::to_string(stumps.size()) + "]";
    if (!s.is_array() || s.size() != 4) throw InputError(at + " is not a stump [feature, threshold, left, right]");
    Stump st;
    st.feature = static_cast<int>(jf::integer(s[0], at + ".feature", 0, features - 1));
    st.threshold = stump_value(s[1], at + ".threshold");
    st.left = stump_value(s[2], at + ".left");
    st.right = stump_value(s[3], at + ".right");
    stumps.push_back(st);
  }
  return GentleBoost(std::move(stumps));
}

// `j` is a file of the current version (upgraded by upgrade_to_current). Field by field, each
// range-checked where it is read, so that a reader sees the whole format in one place.
// NOLINTNEXTLINE(readability-function-size): see above.
void parse_model(const nlohmann::json& j, Model& m) {
  m.labels = label_list(jf::member(j, "labels", "labels"), "labels");
  if (m.labels.size() < 2)
    throw InputError("labels has " + std::to_string(m.labels.size()) + " names (at least 2 needed)");
  for (std::size_t a = 0; a < m.labels.size(); ++a)
    for (std::size_t b = 0; b < a; ++b)
      if (label_key(m.labels[a]) == label_key(m.labels[b]))
        throw InputError("labels names '" + m.labels[a] + "' twice");
  const auto& f = jf::member(j, "features", "features");
  m.features.scales.clear();
  for (const auto& x : jf::array(jf::member(f, "scales", "features.scales"), "features.scales")) {
    m.features.scales.push_back(
        jf::number(x, "features.scales[" + std::to_string(m.features.scales.size()) + "]", 1e-6, 10.0));
  }
  if (m.features.scales.empty() || m.features.scales.size() > 16) {
    throw InputError("features.scales has " + std::to_string(m.features.scales.size()) + " values (1 to 16 allowed)");
  }
  m.features.geodesic_sources = jf::integer_field(f, "geodesic_sources", "features.geodesic_sources", 1, 1024);
  m.features.sdf_rays = jf::integer_field(f, "sdf_rays", "features.sdf_rays", 1, 1024);
  m.features.sdf_cone_degrees = jf::number_field(f, "sdf_cone_degrees", "features.sdf_cone_degrees", 1.0, 180.0);
  m.features.symmetry = jf::boolean(jf::member(f, "symmetry", "features.symmetry"), "features.symmetry");
  m.features.spin = jf::boolean(jf::member(f, "spin", "features.spin"), "features.spin");
  const std::vector<std::string> names = feature_names(m.features);
  // The columns the classifiers were trained on, written beside the options that make them: a
  // list that differs means the file was edited or its options do not belong to it.
  if (j.contains("feature_names") && j["feature_names"] != nlohmann::json(names)) {
    throw InputError("feature_names (" + std::to_string(j["feature_names"].is_array() ? j["feature_names"].size() : 0) +
                     " columns) do not match the feature options (" + std::to_string(names.size()) + " columns)");
  }
  const auto& boost = jf::member(j, "boost", "boost");
  m.boost.rounds = jf::integer_field(boost, "rounds", "boost.rounds", 1, 100000);
  m.boost.bins = jf::integer_field(boost, "bins", "boost.bins", 2, 255);
  const auto& energy = jf::member(j, "energy", "energy");
  m.params.lambda = jf::number_field(energy, "lambda", "energy.lambda", 0.0, 1e6);
  m.params.mu = jf::number_field(energy, "mu", "energy.mu", 0.0, 1e6);
  m.params.nu = jf::number_field(energy, "nu", "energy.nu", 0.0, 1e6);
  const int K = static_cast<int>(m.labels.size());
  const auto& compat = jf::array(jf::member(j, "compat", "compat"), "compat");
  if (static_cast<int>(compat.size()) != K) throw InputError("compat is not labels x labels");
  m.compat.resize(K, K);
  for (int a = 0; a < K; ++a) {
    if (!compat[a].is_array() || static_cast<int>(compat[a].size()) != K)
      throw InputError("compat is not labels x labels");
    for (int b = 0; b < K; ++b) {
      m.compat(a, b) =
          jf::number(compat[a][b], "compat[" + std::to_string(a) + "][" + std::to_string(b) + "]", 0.0, 1e6);
    }
  }
  // Training makes L symmetric with a zero diagonal; the graph cut's expansion moves rely on it.
  for (int a = 0; a < K; ++a) {
    if (m.compat(a, a) != 0) throw InputError("compat[" + std::to_string(a) + "][" + std::to_string(a) + "] is not 0");
    for (int b = 0; b < a; ++b) {
      if (m.compat(a, b) != m.compat(b, a)) {
        throw InputError("compat is not symmetric (compat[" + std::to_string(a) + "][" + std::to_string(b) + "])");
      }
    }
  }
  const auto& cls = jf::array(jf::member(j, "classifiers", "classifiers"), "classifiers");
  if (static_cast<int>(cls.size()) != K) throw InputError("one classifier per label expected");
  const int d = static_cast<int>(names.size());
  // null: a model without the contextual second stage.
  if (!jf::member(j, "context", "context").is_null()) {
    const auto& first = jf::array(jf::member(j["context"], "stage1", "context.stage1"), "context.stage1");
    if (static_cast<int>(first.size()) != K) throw InputError("one first-stage classifier per label expected");
    for (const auto& c : first) {
      m.stage1.push_back(checked_stumps(c, d, "context.stage1[" + std::to_string(m.stage1.size()) + "]"));
    }
  }
  const int d2 = m.stage1.empty() ? d : d + context_columns(K);
  for (const auto& c : cls)
    m.classifiers.push_back(checked_stumps(c, d2, "classifiers[" + std::to_string(m.classifiers.size()) + "]"));
  m.assignment.descriptors = descriptors(m.features);
  m.assignment.scale.assign(d, 1.0f);
  // null: no assignment classifier (fewer than two training meshes, or trained for single meshes).
  if (!jf::member(j, "assignment", "assignment").is_null()) {
    const auto& a = j["assignment"];
    AssignmentModel& am = m.assignment;
    const auto& desc = jf::array(jf::member(a, "descriptors", "assignment.descriptors"), "assignment.descriptors");
    if (desc.size() != am.descriptors.size()) throw InputError("assignment descriptors do not match the features");
    for (std::size_t k = 0; k < desc.size(); ++k) {
      const nlohmann::json want = {am.descriptors[k].name, am.descriptors[k].begin, am.descriptors[k].end};
      if (desc[k] != want)
        throw InputError("assignment descriptor " + jf::describe(desc[k]) + " does not match the features");
    }
    const auto& scale = jf::array(jf::member(a, "scale", "assignment.scale"), "assignment.scale");
    if (static_cast<int>(scale.size()) != d) throw InputError("assignment scale is not one per feature");
    am.scale.clear();
    for (const auto& x : scale) {
      const double v = jf::number(x, "assignment.scale[" + std::to_string(am.scale.size()) + "]", 0.0, 1e30);
      if (!(v > 0)) throw InputError("assignment scale has a value <= 0");
      am.scale.push_back(static_cast<float>(v));
    }
    am.options.candidates = jf::integer_field(a, "candidates", "assignment.candidates", 1, 1000);
    am.options.keep = jf::number_field(a, "keep", "assignment.keep", 0.0, 1.0);
    am.options.max_faces = jf::integer_field(a, "max_faces", "assignment.max_faces", 1, 10000000);
    am.classifier = checked_stumps(jf::member(a, "classifier", "assignment.classifier"),
                                   static_cast<int>(am.descriptors.size()), "assignment.classifier");
    am.trained = true;
  }
  if (j.contains("info")) m.info = j["info"];
}

// Rewrites a file of `version` into the current version, one version at a time; each step adds
// what its version introduced with the value that means "as before" (docs/MODEL_FORMAT.md).
// A step only fills in what is missing or was ignored then; a part that is not of the expected
// kind is left for parse_model to name.
void upgrade_to_current(nlohmann::json& j, int version) {
  auto member_object = [&](const char* key) -> nlohmann::json* {
    return j.contains(key) && j[key].is_object() ? &j[key] : nullptr;
  };
  if (version < 2) {
    // 1 -> 2: the inter-mesh term nu and the assignment classifier (joint labeling). A version 1
    // model labels single meshes as it did; joint labeling with it asks to train again.
    if (auto* energy = member_object("energy")) (*energy)["nu"] = 0.0;
    j["assignment"] = nullptr;
  }
  if (version < 3) {
    // 2 -> 3: the symmetry columns. A file that does not say was trained without them.
    if (auto* f = member_object("features"); f && !f->contains("symmetry")) (*f)["symmetry"] = false;
  }
  if (version < 4) j["context"] = nullptr;  // 3 -> 4: the contextual second stage; none before
  if (version < 5) {
    // 4 -> 5: the spin image columns. A file that does not say was trained without them.
    if (auto* f = member_object("features"); f && !f->contains("spin")) (*f)["spin"] = false;
  }
  j["version"] = kModelVersion;
}

}  // namespace

Model load_model(const fs::path& path) {
  const std::string text = read_regular_file(path);
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(text);
  } catch (const std::exception&) {
    throw InputError(path.string() + ": not a labeling model (not valid JSON; the file is corrupt or of another kind)");
  }
  if (!j.is_object() || !j.contains("format") || j["format"] != kModelFormat)
    throw InputError(path.string() + ": not a labeling model (no \"format\": \"" + kModelFormat + "\")");
  const int version =
      j.contains("version") && j["version"].is_number_integer() && j["version"] >= 1 && j["version"] <= kModelVersion
          ? j["version"].get<int>()
          : -1;
  if (version < 1)
    throw InputError(path.string() + ": labeling model version " +
                     (j.contains("version") ? jf::describe(j["version"]) : "?") +
                     " is not supported (this graft reads versions 1 to " + std::to_string(kModelVersion) +
                     "); train the model again");
  Model m;
  try {
    upgrade_to_current(j, version);
    parse_model(j, m);
  } catch (const InputError& e) {
    throw InputError(path.string() + ": corrupt labeling model: " + e.what());
  } catch (const nlohmann::json::exception&) {
    // parse_model checks every type it reads; this is only a net, without the library's text.
    throw InputError(path.string() + ": corrupt labeling model (a field of an unexpected type)");
  }
  return m;
}

}  // namespace graft::label
