#include "core/synth/database.hpp"

#include <tbb/parallel_for.h>

#include <atomic>
#include <cstdio>
#include <set>

#include "core/mesh/io.hpp"
#include "core/util/atomic_file.hpp"
#include "core/util/error.hpp"

namespace graft::synth {

namespace fs = std::filesystem;

namespace {

std::uint64_t mix(std::uint64_t seed, const std::string& family, int index, std::uint64_t stream) {
  Rng rng(seed * 0x100000001b3ULL ^ stream);
  std::uint64_t h = rng.next();
  for (char ch : family) h = (h ^ static_cast<unsigned char>(ch)) * 0x100000001b3ULL;
  return Rng(h ^ static_cast<std::uint64_t>(index) * 0x9e3779b97f4a7c15ULL).next();
}

std::string two_digits(int i) {
  char buf[16];
  std::snprintf(buf, sizeof buf, "%02d", i);
  return buf;
}

nlohmann::json to_json(const std::map<std::string, double>& values) {
  nlohmann::json j = nlohmann::json::object();
  for (const auto& [k, v] : values) j[k] = v;
  return j;
}

struct Written {
  std::vector<nlohmann::json> meshes;  // one per resolution, in plan order
};

}  // namespace

CreatureParams creature_params(std::uint64_t seed, const std::string& family, int index) {
  Rng rng(mix(seed, family, index, 1));
  return random_valid_params(family, rng);
}

// The whole run in order: the checks, the creatures in parallel, stale files removed, the
// manifest written last.
// NOLINTNEXTLINE(readability-function-size): see above.
nlohmann::json generate_database(const fs::path& out, const DatabaseOptions& options) {
  if (options.count < 1 || options.count > 1000)
    throw InputError("--count must be between 1 and 1000 (got " + std::to_string(options.count) + ")");
  std::error_code ec;
  for (const std::string& family : families()) {
    fs::create_directories(out / family, ec);
    if (ec) throw InputError("cannot create the folder " + (out / family).string() + ": " + ec.message());
  }

  struct Job {
    std::string family;
    int index;
  };
  std::vector<Job> jobs;
  for (const std::string& family : families())
    for (int i = 0; i < options.count; ++i) jobs.push_back({family, i});
  std::size_t total_meshes = 0;
  for (const Job& job : jobs) total_meshes += (options.hires_every > 0 && job.index % options.hires_every == 0) ? 2 : 1;

  std::vector<Written> written(jobs.size());
  std::atomic<std::size_t> done{0};
  // Creatures are independent and each writes its own files, so running them in parallel
  // changes no byte of the output.
  tbb::parallel_for(std::size_t{0}, jobs.size(), [&](std::size_t j) {
    const Job& job = jobs[j];
    const std::string creature = job.family + "_" + two_digits(job.index);
    Rng res_rng(mix(options.seed, job.family, job.index, 2));
    const int lo = static_cast<int>(res_rng.uniform(options.lo_min, options.lo_max));
    std::vector<int> targets{lo};
    std::vector<std::string> resolutions{"lo"};
    if (options.hires_every > 0 && job.index % options.hires_every == 0) {
      targets.push_back(lo * options.hires_factor);
      resolutions.push_back("hi");
    }

    // Parameters that pass the clearance test almost always mesh cleanly; should one not, the
    // creature's own generator draws again (still a function of seed, family and index).
    Rng rng(mix(options.seed, job.family, job.index, 1));
    std::vector<Creature> meshes;
    for (int attempt = 0;; ++attempt) {
      const CreatureParams params = random_valid_params(job.family, rng);
      try {
        meshes = make_creature_resolutions(params, targets);
        break;
      } catch (const InputError&) {
        if (attempt >= 9) throw;
      }
    }

    std::vector<std::string> files;
    for (std::size_t r = 0; r < meshes.size(); ++r)
      files.push_back(job.family + "/" + creature + "_" + resolutions[r] + ".off");
    for (std::size_t r = 0; r < meshes.size(); ++r) {
      const Creature& c = meshes[r];
      const std::string name = creature + "_" + resolutions[r];
      const fs::path mesh_path = out / files[r];
      Mesh mesh = Mesh::from_surface(c.surface, name);
      Labels labels;
      labels.names = c.label_names;
      labels.face = c.face_label;
      mesh.set_labels(labels);
      save_mesh(mesh, mesh_path);
      const fs::path labels_path = psb_labels_path(mesh_path);
      save_psb_labels(labels, labels_path);
      const fs::path canonical_path = mesh_path.parent_path() / (name + "_canonical.csv");
      write_text_atomically(canonical_path, canonical_csv(c.canonical));

      nlohmann::json others = nlohmann::json::array();
      for (std::size_t o = 0; o < files.size(); ++o)
        if (o != r) others.push_back(files[o]);
      written[j].meshes.push_back({{"name", name},
                                   {"family", job.family},
                                   {"creature", creature},
                                   {"resolution", resolutions[r]},
                                   {"target_vertices", targets[r]},
                                   {"vertices", c.surface.num_vertices()},
                                   {"faces", c.surface.num_faces()},
                                   {"labels", c.label_names},
                                   {"files",
                                    {{"mesh", files[r]},
                                     {"labels", job.family + "/" + labels_path.filename().string()},
                                     {"canonical", job.family + "/" + canonical_path.filename().string()}}},
                                   {"same_creature_as", others},
                                   {"proportions", to_json(c.params.proportions)},
                                   {"pose", to_json(c.params.pose)}});
      const std::size_t n = ++done;
      if (options.progress) options.progress(n, total_meshes, name);
    }
  });

  nlohmann::json meshes = nlohmann::json::array();
  std::set<std::string> kept;
  for (const Written& w : written)
    for (const auto& m : w.meshes) {
      meshes.push_back(m);
      for (const auto& [key, file] : m["files"].items()) kept.insert(file.get<std::string>());
    }
  // Leftovers of an earlier, larger run would otherwise join the database scan.
  for (const std::string& family : families()) {
    for (const auto& entry : fs::directory_iterator(out / family, ec)) {
      const std::string rel = family + "/" + entry.path().filename().string();
      if (entry.is_regular_file() && entry.path().filename().string().rfind(family + "_", 0) == 0 && !kept.count(rel))
        fs::remove(entry.path(), ec);
    }
  }

  nlohmann::json families_json = nlohmann::json::object();
  for (const std::string& family : families()) {
    const Skeleton skeleton = build_skeleton(template_params(family));
    nlohmann::json bones = nlohmann::json::array();
    for (std::size_t b = 0; b < skeleton.bones.size(); ++b)
      bones.push_back({{"index", b},
                       {"name", skeleton.bones[b].name},
                       {"part", skeleton.bones[b].part},
                       {"parent", skeleton.bones[b].parent}});
    families_json[family] = {{"labels", family_labels(family)}, {"bones", bones}};
  }
  const nlohmann::json manifest{
      {"generator", "graft generate"},
      {"format", 1},
      {"seed", options.seed},
      {"count", options.count},
      {"up", "+y"},
      {"forward", "+z"},
      {"canonical_columns", {"bone", "bone_name", "part", "t", "angle", "radial", "cap", "rest_x", "rest_y", "rest_z"}},
      {"families", families_json},
      {"meshes", meshes}};
  write_text_atomically(out / "manifest.json", manifest.dump(2) + "\n");
  return manifest;
}

}  // namespace graft::synth
