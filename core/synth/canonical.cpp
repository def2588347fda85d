#include "core/synth/canonical.hpp"

#include <algorithm>
#include <cstdio>
#include <fstream>
#include <limits>
#include <sstream>

#include "core/util/error.hpp"
#include "core/util/read_file.hpp"

namespace graft::synth {

namespace {

constexpr const char* kHeader = "bone,bone_name,part,t,angle,radial,cap,rest_x,rest_y,rest_z";

std::vector<std::string> split(const std::string& line, char sep) {
  std::vector<std::string> out;
  std::string cell;
  std::istringstream in(line);
  while (std::getline(in, cell, sep)) out.push_back(cell);
  if (!line.empty() && line.back() == sep) out.emplace_back();
  return out;
}

}  // namespace

std::string canonical_csv(const CanonicalCoords& coords) {
  std::string out = std::string(kHeader) + "\n";
  out.reserve(out.size() + coords.vertex.size() * 90);
  char row[256];
  for (const CanonicalPoint& p : coords.vertex) {
    std::snprintf(row, sizeof row, "%d,%s,%s,%.6f,%.6f,%.6f,%.6f,%.6f,%.6f,%.6f\n", p.bone,
                  coords.bone_names.at(p.bone).c_str(), coords.bone_parts.at(p.bone).c_str(), p.t, p.angle, p.radial,
                  p.cap, p.rest.x(), p.rest.y(), p.rest.z());
    out += row;
  }
  return out;
}

CanonicalCoords read_canonical_csv(const std::filesystem::path& path) {
  std::istringstream in(read_regular_file(path));  // a FIFO or a folder is refused, not waited on
  std::string line;
  if (!std::getline(in, line) || line != kHeader)
    throw InputError(path.string() + ":1: expected the header '" + std::string(kHeader) + "'");
  CanonicalCoords coords;
  int line_no = 1;
  while (std::getline(in, line)) {
    ++line_no;
    if (line.empty()) continue;
    const std::vector<std::string> cell = split(line, ',');
    const std::string where = path.string() + ":" + std::to_string(line_no);
    if (cell.size() != 10) throw InputError(where + ": expected 10 columns, found " + std::to_string(cell.size()));
    CanonicalPoint p;
    try {
      std::size_t used = 0;
      p.bone = std::stoi(cell[0], &used);
      const auto num = [&](int k) { return std::stod(cell[k]); };
      p.t = num(3);
      p.angle = num(4);
      p.radial = num(5);
      p.cap = num(6);
      p.rest = Vec3(num(7), num(8), num(9));
    } catch (const std::exception&) {
      throw InputError(where + ": not a number");
    }
    if (p.bone < 0 || p.bone > 1000) throw InputError(where + ": bone index out of range");
    if (static_cast<int>(coords.bone_names.size()) <= p.bone) {
      coords.bone_names.resize(p.bone + 1);
      coords.bone_parts.resize(p.bone + 1);
    }
    coords.bone_names[p.bone] = cell[1];
    coords.bone_parts[p.bone] = cell[2];
    coords.vertex.push_back(p);
  }
  return coords;
}

std::vector<int> nearest_canonical(const CanonicalCoords& from, const CanonicalCoords& to) {
  // Brute force within each bone: bones hold a few hundred vertices each, so even two 8k-vertex
  // creatures take a few million distance evaluations (milliseconds).
  int bones = 0;
  for (const auto& p : from.vertex) bones = std::max(bones, p.bone + 1);
  for (const auto& p : to.vertex) bones = std::max(bones, p.bone + 1);
  std::vector<std::vector<int>> by_bone(bones);
  for (int v = 0; v < static_cast<int>(from.vertex.size()); ++v) by_bone[from.vertex[v].bone].push_back(v);
  std::vector<int> nearest(to.vertex.size(), -1);
  for (int v = 0; v < static_cast<int>(to.vertex.size()); ++v) {
    const CanonicalPoint& q = to.vertex[v];
    double best = std::numeric_limits<double>::infinity();
    for (int u : by_bone[q.bone]) {
      const double d = (from.vertex[u].rest - q.rest).squaredNorm();
      if (d < best) {
        best = d;
        nearest[v] = u;
      }
    }
  }
  return nearest;
}

std::vector<int> map_vertex_set(const CanonicalCoords& from, const std::vector<int>& from_vertices,
                                const CanonicalCoords& to) {
  std::vector<char> selected(from.vertex.size(), 0);
  for (int v : from_vertices) {
    if (v < 0 || v >= static_cast<int>(from.vertex.size()))
      throw InputError("map_vertex_set: vertex " + std::to_string(v) + " out of range (0.." +
                       std::to_string(from.vertex.size()) + ")");
    selected[v] = 1;
  }
  const std::vector<int> nearest = nearest_canonical(from, to);
  std::vector<int> out;
  for (int v = 0; v < static_cast<int>(nearest.size()); ++v)
    if (nearest[v] >= 0 && selected[nearest[v]]) out.push_back(v);
  return out;
}

}  // namespace graft::synth
