#include "core/correspond/split.hpp"

#include <cmath>
#include <cstdio>

#include "core/mesh/io.hpp"
#include "core/synth/creature.hpp"
#include "core/synth/database.hpp"
#include "core/util/atomic_file.hpp"
#include "core/util/error.hpp"

namespace graft::correspond {
namespace {

namespace fs = std::filesystem;

// Skinning weight fall-off, in output units (the meshing's joint blend is 0.012).
constexpr double kSkinWidth = 0.02;

struct SkinTerm {
  int bone;
  double weight;
  synth::BoneLocal local;
};

std::vector<std::vector<SkinTerm>> skin_template(const synth::Skeleton& rest, const Surface& s) {
  std::vector<std::vector<SkinTerm>> skin(s.vertices.size());
  for (std::size_t v = 0; v < s.vertices.size(); ++v) {
    std::vector<SkinTerm> terms;
    double dmin = std::numeric_limits<double>::infinity();
    for (std::size_t b = 0; b < rest.bones.size(); ++b) {
      const synth::BoneLocal l = synth::bone_local(rest.bones[b], s.vertices[v]);
      terms.push_back({static_cast<int>(b), 0.0, l});
      dmin = std::min(dmin, l.distance);
    }
    double sum = 0;
    std::vector<SkinTerm> kept;
    for (SkinTerm& t : terms) {
      const double excess = (t.local.distance - dmin) / kSkinWidth;
      if (excess > 4) continue;
      t.weight = std::exp(-excess);
      sum += t.weight;
      kept.push_back(t);
    }
    for (SkinTerm& t : kept) t.weight /= sum;
    skin[v] = std::move(kept);
  }
  return skin;
}

std::string shape_name_split(int i) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "shape_%03d", i);
  return buf;
}

}  // namespace

nlohmann::json generate_correspondence_split(const fs::path& out, const SplitOptions& o) {
  if (o.creatures < 1 || o.poses < 1 || o.creatures * o.poses > 1000)
    throw InputError("correspondence split: creatures x poses must be between 1 and 1000");
  if (o.train_creatures < 0 || o.train_creatures > o.creatures)
    throw InputError("correspondence split: train creatures must be between 0 and " + std::to_string(o.creatures));
  if (o.vertices < 200 || o.vertices > 20000)
    throw InputError("correspondence split: --vertices must be between 200 and 20000");
  const synth::CreatureParams rest_params = synth::template_params(o.family);
  synth::MeshingOptions mo;
  mo.target_vertices = o.vertices;
  const synth::Creature tmpl = synth::make_creature(rest_params, mo);
  const synth::Skeleton rest = synth::build_skeleton(rest_params);
  const auto skin = skin_template(rest, tmpl.surface);
  Labels labels;
  labels.names = tmpl.label_names;
  labels.face = tmpl.face_label;
  const std::string canonical = synth::canonical_csv(tmpl.canonical);

  std::error_code ec;
  for (const char* sub : {"train", "test"}) {
    fs::create_directories(out / sub, ec);
    if (ec) throw InputError("cannot create the folder " + (out / sub).string() + ": " + ec.message());
  }
  nlohmann::json manifest = {{"family", o.family},
                             {"creatures", o.creatures},
                             {"poses", o.poses},
                             {"train_creatures", o.train_creatures},
                             {"seed", o.seed},
                             {"vertices", tmpl.surface.num_vertices()},
                             {"faces", tmpl.surface.num_faces()},
                             {"shapes", nlohmann::json::array()}};
  const int total = o.creatures * o.poses;
  for (int c = 0; c < o.creatures; ++c) {
    // Bodies and poses from the generator's own draws: creature c's proportions, creature
    // (creatures + p)'s pose, so that poses and bodies vary independently.
    const synth::CreatureParams body = synth::creature_params(o.seed, o.family, c);
    for (int p = 0; p < o.poses; ++p) {
      synth::CreatureParams params = body;
      params.pose = synth::creature_params(o.seed, o.family, o.creatures + p).pose;
      const synth::Skeleton skel = synth::build_skeleton(params);
      Surface s = tmpl.surface;
      for (std::size_t v = 0; v < s.vertices.size(); ++v) {
        Vec3 x = Vec3::Zero();
        for (const SkinTerm& t : skin[v])
          x += t.weight * synth::bone_point(skel.bones[t.bone], t.local.t, t.local.u, t.local.v, t.local.cap);
        s.vertices[v] = x;
      }
      const int index = c * o.poses + p;
      const bool train = c < o.train_creatures;
      const fs::path mesh_path = out / (train ? "train" : "test") / (shape_name_split(index) + ".off");
      Mesh mesh = Mesh::from_surface(s, mesh_path.string());
      mesh.set_labels(labels);
      fs::path canon = mesh_path;
      canon.replace_filename(shape_name_split(index) + "_canonical.csv");
      write_text_atomically(canon, canonical);
      save_mesh_and_labels(mesh, mesh_path);
      manifest["shapes"].push_back(
          {{"name", shape_name_split(index)}, {"creature", c}, {"pose", p}, {"split", train ? "train" : "test"}});
      if (o.progress) o.progress(static_cast<std::size_t>(index) + 1, static_cast<std::size_t>(total), "shape");
    }
  }
  write_text_atomically(out / "split.json", manifest.dump(2) + "\n");
  return manifest;
}

}  // namespace graft::correspond
