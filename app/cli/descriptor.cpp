// `graft descriptor MESH [--labels FILE] [--method exact|heat] [--normalized] --out FILE.csv`
#include <cmath>
#include <cstdio>
#include <string>

#include "app/cli/command.hpp"
#include "app/cli/options.hpp"
#include "core/mesh/io.hpp"
#include "core/util/atomic_file.hpp"
#include "core/util/error.hpp"

namespace graft::cli::descriptor_command {
namespace {

struct Args {
  std::string mesh;
  std::string labels;
  std::string out;
  bool normalized = false;
  std::string normalization = semantic::to_string(semantic::kDefaultNormalization);
  IndexingFlags flags;
};

int run(const Args& a) {
  LoadOptions lo;
  lo.require_labels = true;
  if (!a.labels.empty()) lo.labels = a.labels;
  const Mesh mesh = load_mesh(a.mesh, lo);
  auto opts = database_options(a.flags, "descriptor");
  const auto d = semantic::cached_descriptor(mesh, opts);
  const Eigen::MatrixXd m = a.normalized ? d->normalized(semantic::parse_normalization(a.normalization)) : d->distance;
  write_file_atomically(a.out, [&](std::ostream& out) {
    std::string buf;
    for (int l = 0; l < d->num_labels(); ++l) buf += (l ? "," : "") + d->labels[l];
    buf += "\n";
    char num[32];
    for (int v = 0; v < m.rows(); ++v) {
      for (int l = 0; l < m.cols(); ++l) {
        if (l) buf += ',';
        if (std::isfinite(m(v, l))) {
          std::snprintf(num, sizeof num, "%.9g", m(v, l));
          buf += num;
        } else {
          buf += "inf";
        }
      }
      buf += '\n';
    }
    out << buf;
  });
  return 0;
}

const Registration reg{
    "descriptor", "writes the per-vertex semantic descriptor as CSV", [](CLI::App& cmd) {
      auto a = std::make_shared<Args>();
      cmd.add_option("mesh", a->mesh, "labeled mesh (.off .obj .ply .stl)")->required();
      cmd.add_option("--labels", a->labels, "label file (default: found next to the mesh)");
      cmd.add_option("--out", a->out, "CSV: a header of label names, one row per vertex")->required();
      cmd.add_flag("--normalized", a->normalized, "scale the distances (see --normalization)");
      cmd.add_option("--normalization", a->normalization, "with --normalized: max (per label) or area")
          ->check(CLI::IsMember({"max", "area", "none"}))
          ->capture_default_str();
      add_indexing_flags(cmd, a->flags);
      return [a] { return run(*a); };
    }};

}  // namespace
}  // namespace graft::cli::descriptor_command
