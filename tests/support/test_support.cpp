#include "tests/support/test_support.hpp"

#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <fstream>
#include <algorithm>
#include <map>
#include <random>
#include <sstream>

namespace graft::test {
namespace {
// Every test and every executable it starts reads and writes the application's settings in a
// folder of its own, never the user's ~/.config/graft (set before main, inherited by children).
const bool g_config_dir_set = [] {
  const std::string dir = (fs::temp_directory_path() / ("graft_test_config_" + std::to_string(::getpid()))).string();
  ::setenv("GRAFT_CONFIG_DIR", dir.c_str(), 1);
  return true;
}();
}  // namespace

fs::path temp_dir(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() / ("graft_test_" + std::to_string(::getpid())) / name;
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

void write_file(const fs::path& path, const std::string& text) {
  fs::create_directories(path.parent_path());
  std::ofstream out(path, std::ios::binary);
  out << text;
}

std::string read_file(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

fs::path psb_dir() {
  const fs::path dir = fs::path(GRAFT_SHARED_DIR) / "data" / "psb";
  std::error_code ec;
  if (fs::is_directory(dir, ec)) return dir;
  // CI always has ../shared: there a test that would skip for want of it fails instead (the
  // failure recorded here outlasts the caller's GTEST_SKIP), so that a moved folder cannot pass
  // CI with the PSB tests silently unrun.
  const char* require = std::getenv("GRAFT_REQUIRE_SHARED");
  if (require && std::string(require) == "1")
    ADD_FAILURE() << "GRAFT_REQUIRE_SHARED=1 but " << dir << " is not a folder";
  return {};
}

Surface octahedron() {
  Surface s;
  s.vertices = {{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}};
  s.faces = {{0, 2, 4}, {2, 1, 4}, {1, 3, 4}, {3, 0, 4}, {2, 0, 5}, {1, 2, 5}, {3, 1, 5}, {0, 3, 5}};
  return s;
}

Surface midpoint_subdivide(const Surface& s, std::vector<int>* face_parent) {
  Surface out;
  out.vertices = s.vertices;
  std::map<std::pair<int, int>, int> mid;
  auto midpoint = [&](int a, int b) {
    const auto key = std::minmax(a, b);
    auto [it, inserted] = mid.try_emplace({key.first, key.second}, out.num_vertices());
    if (inserted) out.vertices.push_back(0.5 * (s.vertices[a] + s.vertices[b]));
    return it->second;
  };
  if (face_parent) face_parent->clear();
  for (int f = 0; f < s.num_faces(); ++f) {
    const Tri& t = s.faces[f];
    const int ab = midpoint(t[0], t[1]), bc = midpoint(t[1], t[2]), ca = midpoint(t[2], t[0]);
    out.faces.push_back({t[0], ab, ca});
    out.faces.push_back({ab, t[1], bc});
    out.faces.push_back({ca, bc, t[2]});
    out.faces.push_back({ab, bc, ca});
    if (face_parent) face_parent->insert(face_parent->end(), 4, f);
  }
  return out;
}

Surface icosphere(int subdivisions, double radius) {
  Surface s = octahedron();
  for (int i = 0; i < subdivisions; ++i) s = midpoint_subdivide(s);
  for (Vec3& p : s.vertices) p = p.normalized() * radius;
  return s;
}

std::pair<Surface, Labels> lopsided_creature(int variant, int subdivisions) {
  Surface s = test::icosphere(subdivisions);
  std::mt19937 rng(variant);
  std::uniform_real_distribution<double> u(-0.1, 0.1);
  const double stretch = 1.0 + u(rng), neck = 0.55 + u(rng);
  Labels l;
  l.names = {"tip", "head", "body"};
  for (const Tri& t : s.faces) {
    const double z = (s.vertices[t[0]].z() + s.vertices[t[1]].z() + s.vertices[t[2]].z()) / 3;
    l.face.push_back(z > 0.8 ? 0 : z > 0 ? 1 : 2);
  }
  for (auto& p : s.vertices) {
    const double t = std::clamp((p.z() + 0.2) / 0.4, 0.0, 1.0);
    const double r = 1.0 - (1.0 - neck) * t * t * (3 - 2 * t);
    p = Vec3(p.x() * r, p.y() * r, p.z() * (p.z() > 0 ? 1.4 * stretch : 1.0));
  }
  return {s, l};
}

std::string q(const fs::path& path) { return "'" + path.string() + "'"; }

RunResult run_graft(const std::string& args) {
  const fs::path dir = temp_dir("run_graft_io");
  const fs::path out = dir / "out.txt", err = dir / "err.txt";
  const std::string cmd =
      std::string("'") + GRAFT_EXE + "' " + args + " >'" + out.string() + "' 2>'" + err.string() + "'";
  const int status = std::system(cmd.c_str());
  RunResult r;
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  r.out = read_file(out);
  r.err = read_file(err);
  return r;
}

int replay_gui(const fs::path& dir, const std::string& script, std::string& err) {
  write_file(dir / "script.txt", script);
  const fs::path db = GRAFT_DEFAULT_DB;
  const std::string cmd = "cd '" + db.parent_path().string() + "' && '" + GRAFT_EXE + "' gui --db '" +
                          db.filename().string() + "' --headless --replay '" + (dir / "script.txt").string() +
                          "' --screenshot-dir '" + dir.string() + "' 2>'" + (dir / "err.txt").string() + "'";
  const int status = std::system(cmd.c_str());
  err = read_file(dir / "err.txt");
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

bool have_default_db() { return fs::exists(fs::path(GRAFT_DEFAULT_DB) / "biped" / "biped_00_lo.off"); }

std::unique_ptr<IndexedPair> index_pair(const Mesh& a, const Mesh& b) {
  auto p = std::make_unique<IndexedPair>();
  semantic::DatabaseOptions o;
  o.method = geodesic::Method::Heat;
  o.use_cache = false;
  p->db.add(std::make_shared<Mesh>(a), o);
  p->db.add(std::make_shared<Mesh>(b), o);
  p->index = std::make_unique<select::QueryIndex>(p->db);
  return p;
}

}  // namespace graft::test
