#include "core/semantic/database.hpp"

#include <tbb/global_control.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <limits>
#include <set>

#include "core/mesh/io.hpp"
#include "core/util/error.hpp"
#include "core/util/text.hpp"
#include "core/util/timing.hpp"

namespace graft::semantic {
namespace {

std::unique_ptr<tbb::global_control> limit_threads(int threads) {
  if (threads <= 0) return nullptr;
  return std::make_unique<tbb::global_control>(tbb::global_control::max_allowed_parallelism,
                                               static_cast<std::size_t>(threads));
}

}  // namespace

std::shared_ptr<const Descriptor> cached_descriptor(const Mesh& mesh, const DatabaseOptions& options,
                                                    bool* from_cache) {
  if (from_cache) *from_cache = false;
  const DescriptorCache cache(options.cache_dir.empty() ? default_cache_dir() : options.cache_dir);
  const std::uint64_t key = descriptor_key(mesh, options.method);
  if (options.use_cache) {
    if (auto d = cache.load(key, mesh.num_vertices())) {
      if (d->labels == mesh.label_names()) {
        if (from_cache) *from_cache = true;
        return std::make_shared<const Descriptor>(std::move(*d));
      }
    }
  }
  DescriptorOptions dopt;
  dopt.method = options.method;
  auto d = std::make_shared<const Descriptor>(compute_descriptor(mesh, dopt));
  if (options.use_cache) cache.store(key, *d);
  return d;
}

namespace {

// One folder of Database::scan. Folder links are not followed (as a plain recursive walk would
// not), so a link loop cannot recurse; what cannot be read is reported, not silently dropped.
void scan_folder(const fs::path& dir, std::vector<fs::path>& files, std::vector<std::string>* skipped) {
  auto skip = [&](const std::string& why) {
    if (skipped) skipped->push_back(why);
  };
  std::error_code ec;
  fs::directory_iterator it(dir, ec);
  if (ec) return skip(dir.string() + ": cannot read the folder (" + ec.message() + ")");
  for (; it != fs::directory_iterator(); it.increment(ec)) {
    if (ec) return skip(dir.string() + ": cannot list the folder (" + ec.message() + ")");
    const fs::path& path = it->path();
    const fs::file_status own = it->symlink_status(ec);
    if (ec) {
      skip(path.string() + ": cannot read (" + ec.message() + ")");
      continue;
    }
    if (fs::is_directory(own)) {
      // A folder named like a mesh is searched like any folder, but said: it may be a mistake.
      if (is_mesh_file(path)) skip(path.string() + ": is a folder, not a mesh file (searched as a folder)");
      scan_folder(path, files, skipped);
      continue;
    }
    if (!is_mesh_file(path) || path.filename().string()[0] == '.') continue;
    const fs::file_status target = fs::status(path, ec);
    if (ec || !fs::exists(target)) {
      skip(path.string() +
           (fs::is_symlink(own) ? ": a dangling or looping symbolic link" : ": cannot read (" + ec.message() + ")"));
    } else if (fs::is_directory(target)) {
      if (!fs::is_symlink(own))
        skip(path.string() + ": is a folder, not a mesh file");
      else
        skip(path.string() + ": a link to a folder, not a mesh file");
    } else if (!fs::is_regular_file(target)) {
      skip(path.string() + ": not a regular file (a FIFO, device or socket)");
    } else {
      files.push_back(path);
    }
  }
}

}  // namespace

std::vector<fs::path> Database::scan(const fs::path& dir, std::vector<std::string>* skipped) {
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) throw InputError(dir.string() + ": not a folder");
  std::vector<fs::path> files;
  scan_folder(dir, files, skipped);
  std::sort(files.begin(), files.end());
  if (skipped) std::sort(skipped->begin(), skipped->end());
  return files;
}

Database Database::open(const fs::path& dir, const DatabaseOptions& options) {
  Database db;
  db.dir_ = dir;
  const auto files = scan(dir, &db.skipped_);
  if (files.empty()) throw InputError(dir.string() + ": no mesh files (.off .obj .ply .stl) in this folder");
  db.entries_.resize(files.size());
  const auto guard = limit_threads(options.threads);
  std::atomic<std::size_t> done{0};
  // One task per mesh; each descriptor parallelizes over its labels inside (TBB nests them).
  tbb::parallel_for(std::size_t{0}, files.size(), [&](std::size_t i) {
    DatabaseEntry& e = db.entries_[i];
    e = load_entry(files[i], options);
    const std::size_t n = ++done;
    if (options.progress) options.progress(n, files.size(), e.path.filename().string());
  });
  db.rebuild_label_space();
  return db;
}

DatabaseEntry Database::load_entry(const fs::path& file, const DatabaseOptions& options) {
  DatabaseEntry e;
  e.path = file;
  try {
    const auto t0 = std::chrono::steady_clock::now();
    auto mesh = std::make_shared<Mesh>(load_mesh(file));
    e.load_ms = ms_since(t0);
    e.warnings = mesh->warnings;
    if (mesh->has_labels()) {
      const auto t1 = std::chrono::steady_clock::now();
      e.descriptor = cached_descriptor(*mesh, options, &e.from_cache);
      e.descriptor_ms = e.from_cache ? 0.0 : ms_since(t1);
    } else {
      e.warnings.push_back("no labels: listed as unlabeled and skipped by queries");
    }
    e.mesh = std::move(mesh);
  } catch (const std::exception& ex) {
    e.error = ex.what();
  }
  return e;
}

Database Database::from_entries(fs::path dir, std::vector<DatabaseEntry> entries, std::vector<std::string> skipped) {
  Database db;
  db.dir_ = std::move(dir);
  db.entries_ = std::move(entries);
  db.skipped_ = std::move(skipped);
  db.rebuild_label_space();
  return db;
}

const DatabaseEntry& Database::add(std::shared_ptr<const Mesh> mesh, const DatabaseOptions& options) {
  DatabaseEntry e;
  e.path = mesh->origin;
  if (mesh->has_labels()) e.descriptor = cached_descriptor(*mesh, options, &e.from_cache);
  e.mesh = std::move(mesh);
  entries_.push_back(std::move(e));
  rebuild_label_space();
  return entries_.back();
}

void Database::rebuild_label_space() {
  std::set<std::string> keys;
  for (const auto& e : entries_) {
    if (e.descriptor)
      for (const auto& n : e.descriptor->labels) keys.insert(label_key(n));
  }
  label_space_.assign(keys.begin(), keys.end());
  for (auto& e : entries_) {
    e.label_index.clear();
    if (!e.descriptor) continue;
    for (const auto& n : e.descriptor->labels) {
      e.label_index.push_back(static_cast<int>(
          std::lower_bound(label_space_.begin(), label_space_.end(), label_key(n)) - label_space_.begin()));
    }
  }
}

int Database::num_labeled() const {
  return static_cast<int>(
      std::count_if(entries_.begin(), entries_.end(), [](const DatabaseEntry& e) { return e.labeled(); }));
}

long Database::total_labeled_vertices() const {
  long n = 0;
  for (const auto& e : entries_)
    if (e.labeled()) n += e.mesh->num_vertices();
  return n;
}

const DatabaseEntry* Database::find(const fs::path& path) const {
  std::error_code ec;
  const fs::path want = fs::weakly_canonical(path, ec);
  for (const auto& e : entries_) {
    if (fs::weakly_canonical(e.path, ec) == want) return &e;
  }
  return nullptr;
}

Eigen::MatrixXd aligned_descriptor(const Descriptor& d, const std::vector<std::string>& space,
                                   Normalization normalization) {
  Eigen::MatrixXd out = Eigen::MatrixXd::Constant(d.num_vertices(), static_cast<int>(space.size()),
                                                  std::numeric_limits<double>::infinity());
  const Eigen::VectorXd s = d.scale(normalization);
  for (int l = 0; l < d.num_labels(); ++l) {
    const auto it = std::lower_bound(space.begin(), space.end(), label_key(d.labels[l]));
    if (it == space.end() || *it != label_key(d.labels[l])) continue;
    out.col(static_cast<int>(it - space.begin())) = d.distance.col(l) / s[l];
  }
  return out;
}

}  // namespace graft::semantic
