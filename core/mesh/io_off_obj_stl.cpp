// The OFF, OBJ and STL readers.
#include "core/mesh/io_detail.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <limits>
#include <map>
#include <set>
#include <sstream>

#include "core/util/error.hpp"
#include "core/util/text.hpp"

// The readers are ours, not OpenMesh's: OpenMesh's readers drop non-manifold faces and bad
// indices with a console message, while Graft must reject or repair them with an error that
// names the file, the line and the element.

namespace graft::io_detail {

// ------------------------------------------------------------------ OFF
MeshFile read_off(const fs::path& path, const std::string& data) {
  const auto tok = tokenize(data);
  std::size_t i = 0;
  auto need = [&](const char* what) -> const Token& {
    if (i >= tok.size()) {
      throw InputError(path.string() + ": truncated: the file ends where " + std::string(what) + " was expected");
    }
    return tok[i++];
  };
  const Token& head = need("the OFF header");
  std::string h(head.text);
  if (h.size() < 3 || h.substr(h.size() - 3) != "OFF") {
    throw InputError(path.string() + ":1: not an OFF file (header '" + quote_excerpt(h) + "')");
  }
  const bool with_color = h.find('C') != std::string::npos;
  const bool with_normal = h.find('N') != std::string::npos;
  const long nv = parse_long(path, need("the vertex count"), "vertex count");
  const long nf = parse_long(path, need("the face count"), "face count");
  parse_long(path, need("the edge count"), "edge count");  // the edge count; any value is fine
  if (nv < 0 || nf < 0) throw InputError(path.string() + ": negative element counts in the header");
  // The counts are checked against what the file holds before anything is allocated for them:
  // a vertex takes 3 numbers, a face at least 4.
  const std::size_t left = tok.size() - i;
  if (static_cast<unsigned long>(nv) > left / 3 || static_cast<unsigned long>(nf) > left / 4) {
    throw InputError(path.string() + ": truncated: the header promises " + std::to_string(nv) + " vertices and " +
                     std::to_string(nf) + " faces, but the file ends after " + std::to_string(left) +
                     " numbers (each vertex needs 3, each face at least 4)");
  }
  MeshFile file;
  file.vertices.reserve(nv);
  const int vertex_extra = (with_normal ? 3 : 0);
  for (long v = 0; v < nv; ++v) {
    const std::string what = "vertex " + std::to_string(v) + " (of " + std::to_string(nv) + ")";
    const Token& tx = need(what.c_str());
    const Token& ty = need(what.c_str());
    const Token& tz = need(what.c_str());
    file.vertices.emplace_back(parse_double(path, tx, "coordinate"), parse_double(path, ty, "coordinate"),
                               parse_double(path, tz, "coordinate"));
    // Skip normals and colors on the same line.
    i += vertex_extra;
    if (with_color) {
      while (i < tok.size() && tok[i].line == tx.line) ++i;
    }
  }
  file.polygons.reserve(nf);
  for (long f = 0; f < nf; ++f) {
    const std::string what = "face " + std::to_string(f) + " (of " + std::to_string(nf) + ")";
    const Token& tc = need(what.c_str());
    const long count = parse_long(path, tc, "face size");
    if (count < 3 || static_cast<unsigned long>(count) > tok.size() - i) {
      throw InputError(path.string() + ":" + std::to_string(tc.line) + ": face " + std::to_string(f) + " has size " +
                       std::to_string(count) + (count < 3 ? " (at least 3 needed)" : " (more than the file holds)"));
    }
    std::vector<int> poly(count);
    for (long k = 0; k < count; ++k) {
      const Token& t = need(what.c_str());
      if (t.line != tc.line) {
        throw InputError(path.string() + ":" + std::to_string(tc.line) + ": face " + std::to_string(f) +
                         " lists fewer than its " + std::to_string(count) + " vertex indices");
      }
      const long v = parse_long(path, t, "vertex index");
      // Checked here, before the narrowing to int could turn 2^32 + 1 into a valid index.
      if (v < 0 || v >= nv) {
        throw InputError(path.string() + ":" + std::to_string(tc.line) + ": face " + std::to_string(f) +
                         " refers to vertex " + std::to_string(v) + ", but the file has " + std::to_string(nv) +
                         " vertices");
      }
      poly[k] = static_cast<int>(v);
    }
    // Colors after the indices on the same line are ignored.
    while (i < tok.size() && tok[i].line == tc.line) ++i;
    file.polygons.push_back(std::move(poly));
    file.polygon_line.push_back(tc.line);
  }
  check_vertex_indices(path, file);
  return file;
}

// ------------------------------------------------------------------ OBJ
MeshFile read_obj(const fs::path& path, const std::string& data) {
  MeshFile file;
  std::istringstream in(data);
  std::string line;
  int line_no = 0;
  while (std::getline(in, line)) {
    ++line_no;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    const auto tok = tokenize(line, 0, line_no);
    if (tok.empty()) continue;
    if (tok[0].text == "v") {
      if (tok.size() < 4)
        throw InputError(path.string() + ":" + std::to_string(line_no) + ": vertex with fewer than 3 coordinates");
      file.vertices.emplace_back(parse_double(path, tok[1], "coordinate"), parse_double(path, tok[2], "coordinate"),
                                 parse_double(path, tok[3], "coordinate"));
    } else if (tok[0].text == "f") {
      std::vector<int> poly;
      for (std::size_t k = 1; k < tok.size(); ++k) {
        const std::string_view ref = tok[k].text.substr(0, tok[k].text.find('/'));
        const long idx = parse_long(path, {ref, line_no}, "vertex index");
        const long n = static_cast<long>(file.vertices.size());
        if (idx == 0)
          throw InputError(path.string() + ":" + std::to_string(line_no) + ": vertex index 0 (OBJ indices start at 1)");
        const long v = idx > 0 ? idx - 1 : n + idx;
        // A relative index must name a vertex before the face; an absolute one is checked against
        // the whole file below, once it fits an int (so that 2^32 + 1 cannot wrap to a valid one).
        if (v < 0 || v > std::numeric_limits<int>::max()) {
          throw InputError(path.string() + ":" + std::to_string(line_no) + ": face " +
                           std::to_string(file.polygons.size()) + " refers to vertex " +
                           quote_excerpt(std::string(ref)) + ", which does not exist");
        }
        poly.push_back(static_cast<int>(v));
      }
      file.polygons.push_back(std::move(poly));
      file.polygon_line.push_back(line_no);
    }
  }
  check_vertex_indices(path, file);
  return file;
}

// ------------------------------------------------------------------ STL
MeshFile read_stl(const fs::path& path, const std::string& data) {
  MeshFile file;
  std::map<std::array<double, 3>, int> index;
  auto vertex = [&](double x, double y, double z) {
    if (!std::isfinite(x) || !std::isfinite(y) || !std::isfinite(z)) {
      throw InputError(path.string() + ": a vertex of facet " + std::to_string(file.polygons.size()) +
                       " is not finite");
    }
    auto [it, inserted] = index.try_emplace({x, y, z}, static_cast<int>(file.vertices.size()));
    if (inserted) file.vertices.emplace_back(x, y, z);
    return it->second;
  };
  bool binary = false;
  if (data.size() >= 84) {
    std::uint32_t n = 0;
    std::memcpy(&n, data.data() + 80, 4);
    binary = data.size() == 84 + 50ull * n;
    if (!binary && data.compare(0, 5, "solid") != 0) {
      throw InputError(path.string() + ": truncated binary STL: header says " + std::to_string(n) +
                       " facets, the file holds " + std::to_string((data.size() - 84) / 50));
    }
  }
  if (binary) {
    std::uint32_t n = 0;
    std::memcpy(&n, data.data() + 80, 4);
    for (std::uint32_t f = 0; f < n; ++f) {
      const char* rec = data.data() + 84 + 50ull * f;
      float c[12];
      std::memcpy(c, rec, sizeof c);
      std::vector<int> poly;
      for (int k = 0; k < 3; ++k) poly.push_back(vertex(c[3 + 3 * k], c[4 + 3 * k], c[5 + 3 * k]));
      file.polygons.push_back(std::move(poly));
      file.polygon_line.push_back(0);
    }
    return file;
  }
  const auto tok = tokenize(data);
  std::vector<int> poly;
  for (std::size_t i = 0; i < tok.size(); ++i) {
    if (tok[i].text == "vertex") {
      if (i + 3 >= tok.size())
        throw InputError(path.string() + ":" + std::to_string(tok[i].line) + ": truncated vertex");
      poly.push_back(vertex(parse_double(path, tok[i + 1], "coordinate"), parse_double(path, tok[i + 2], "coordinate"),
                            parse_double(path, tok[i + 3], "coordinate")));
      i += 3;
    } else if (tok[i].text == "endfacet") {
      file.polygons.push_back(poly);
      file.polygon_line.push_back(tok[i].line);
      poly.clear();
    }
  }
  if (!poly.empty()) throw InputError(path.string() + ": truncated: the last facet has no 'endfacet'");
  if (file.polygons.empty()) throw InputError(path.string() + ": no facets found (not an STL file?)");
  check_vertex_indices(path, file);
  return file;
}

}  // namespace graft::io_detail
