#include "core/mesh/io.hpp"

#include <spdlog/spdlog.h>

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

#include "core/mesh/topology.hpp"
#include "core/util/atomic_file.hpp"
#include "core/util/error.hpp"
#include "core/util/read_file.hpp"
#include "core/util/text.hpp"

// The readers are ours, not OpenMesh's: OpenMesh's readers drop non-manifold faces and bad
// indices with a console message, while Graft must reject or repair them with an error that
// names the file, the line and the element.

namespace graft {
namespace {

std::string lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return s;
}

std::string read_all(const fs::path& path) { return read_regular_file(path); }

std::string at_line(const fs::path& path, int line) {
  return path.string() + (line > 0 ? ":" + std::to_string(line) : "");
}

// A token of a text file with the line it came from.
struct Token {
  std::string_view text;
  int line;
};

// Splits text into whitespace-separated tokens, dropping `#` comments.
std::vector<Token> tokenize(const std::string& data, std::size_t start = 0, int first_line = 1) {
  std::vector<Token> tokens;
  int line = first_line;
  std::size_t i = start;
  const std::size_t n = data.size();
  while (i < n) {
    const char c = data[i];
    if (c == '\n') {
      ++line;
      ++i;
    } else if (std::isspace(static_cast<unsigned char>(c))) {
      ++i;
    } else if (c == '#') {
      while (i < n && data[i] != '\n') ++i;
    } else {
      const std::size_t b = i;
      while (i < n && !std::isspace(static_cast<unsigned char>(data[i])) && data[i] != '#') ++i;
      tokens.push_back({std::string_view(data).substr(b, i - b), line});
    }
  }
  return tokens;
}

double parse_double(const fs::path& path, const Token& t, const char* what) {
  std::string s(t.text);
  char* end = nullptr;
  errno = 0;
  const double v = std::strtod(s.c_str(), &end);
  if (end == s.c_str() || *end != '\0') {
    throw InputError(path.string() + ":" + std::to_string(t.line) + ": " + what + " '" + quote_excerpt(s) +
                     "' is not a number");
  }
  if (!std::isfinite(v)) {
    throw InputError(path.string() + ":" + std::to_string(t.line) + ": " + what + " is " + quote_excerpt(s) +
                     " (not finite)");
  }
  return v;
}

long parse_long(const fs::path& path, const Token& t, const char* what) {
  std::string s(t.text);
  char* end = nullptr;
  errno = 0;
  const long v = std::strtol(s.c_str(), &end, 10);
  if (end == s.c_str() || *end != '\0' || errno == ERANGE) {
    throw InputError(path.string() + ":" + std::to_string(t.line) + ": " + what + " '" + quote_excerpt(s) +
                     "' is not an integer");
  }
  return v;
}

// A number read from a file, for a message: integers as integers, anything else as %g.
std::string format_number(double v) {
  char buf[32];
  if (v == std::floor(v) && std::fabs(v) < 1e15) {
    std::snprintf(buf, sizeof buf, "%.0f", v);
  } else {
    std::snprintf(buf, sizeof buf, "%g", v);
  }
  return buf;
}

// Label names are echoed into JSON, CSV headers, the window and messages: they must be printable
// UTF-8, and distinct (labels are matched by name, case-insensitively).
void check_label_names(const fs::path& path, int line, const std::vector<std::string>& names) {
  std::set<std::string> seen;
  for (const auto& n : names) {
    if (!is_printable_utf8(n)) {
      throw InputError(at_line(path, line) + ": label name '" + quote_excerpt(n) +
                       "' is not printable UTF-8 text");
    }
    if (!seen.insert(label_key(n)).second) {
      throw InputError(at_line(path, line) + ": label name '" + quote_excerpt(n) + "' is given twice");
    }
  }
}

void check_vertex_indices(const fs::path& path, const MeshFile& file) {
  const long n = static_cast<long>(file.vertices.size());
  for (std::size_t f = 0; f < file.polygons.size(); ++f) {
    const auto& poly = file.polygons[f];
    if (poly.size() < 3) {
      throw InputError(path.string() + (file.polygon_line[f] ? ":" + std::to_string(file.polygon_line[f]) : "") +
                       ": face " + std::to_string(f) + " has " + std::to_string(poly.size()) +
                       " vertices (at least 3 needed)");
    }
    for (int v : poly) {
      if (v < 0 || v >= n) {
        throw InputError(path.string() + (file.polygon_line[f] ? ":" + std::to_string(file.polygon_line[f]) : "") +
                         ": face " + std::to_string(f) + " refers to vertex " + std::to_string(v) +
                         ", but the file has " + std::to_string(n) + " vertices");
      }
    }
  }
}

// ------------------------------------------------------------------ OFF
MeshFile read_off(const fs::path& path, const std::string& data) {
  const auto tok = tokenize(data);
  std::size_t i = 0;
  auto need = [&](const char* what) -> const Token& {
    if (i >= tok.size()) {
      throw InputError(path.string() + ": truncated: the file ends where " + std::string(what) +
                       " was expected");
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
      throw InputError(path.string() + ":" + std::to_string(tc.line) + ": face " + std::to_string(f) +
                       " has size " + std::to_string(count) +
                       (count < 3 ? " (at least 3 needed)" : " (more than the file holds)"));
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
      if (tok.size() < 4) throw InputError(path.string() + ":" + std::to_string(line_no) + ": vertex with fewer than 3 coordinates");
      file.vertices.emplace_back(parse_double(path, tok[1], "coordinate"), parse_double(path, tok[2], "coordinate"),
                                 parse_double(path, tok[3], "coordinate"));
    } else if (tok[0].text == "f") {
      std::vector<int> poly;
      for (std::size_t k = 1; k < tok.size(); ++k) {
        const std::string_view ref = tok[k].text.substr(0, tok[k].text.find('/'));
        const long idx = parse_long(path, {ref, line_no}, "vertex index");
        const long n = static_cast<long>(file.vertices.size());
        if (idx == 0) throw InputError(path.string() + ":" + std::to_string(line_no) + ": vertex index 0 (OBJ indices start at 1)");
        const long v = idx > 0 ? idx - 1 : n + idx;
        // A relative index must name a vertex before the face; an absolute one is checked against
        // the whole file below, once it fits an int (so that 2^32 + 1 cannot wrap to a valid one).
        if (v < 0 || v > std::numeric_limits<int>::max()) {
          throw InputError(path.string() + ":" + std::to_string(line_no) + ": face " + std::to_string(file.polygons.size()) +
                           " refers to vertex " + quote_excerpt(std::string(ref)) + ", which does not exist");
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
      throw InputError(path.string() + ": a vertex of facet " + std::to_string(file.polygons.size()) + " is not finite");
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
      if (i + 3 >= tok.size()) throw InputError(path.string() + ":" + std::to_string(tok[i].line) + ": truncated vertex");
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

// ------------------------------------------------------------------ PLY
enum class PlyType { I8, U8, I16, U16, I32, U32, F32, F64 };

PlyType ply_type(const fs::path& path, const std::string& name) {
  static const std::map<std::string, PlyType> types = {
      {"char", PlyType::I8},    {"int8", PlyType::I8},     {"uchar", PlyType::U8},   {"uint8", PlyType::U8},
      {"short", PlyType::I16},  {"int16", PlyType::I16},   {"ushort", PlyType::U16}, {"uint16", PlyType::U16},
      {"int", PlyType::I32},    {"int32", PlyType::I32},   {"uint", PlyType::U32},   {"uint32", PlyType::U32},
      {"float", PlyType::F32},  {"float32", PlyType::F32}, {"double", PlyType::F64}, {"float64", PlyType::F64}};
  auto it = types.find(name);
  if (it == types.end()) throw InputError(path.string() + ": unknown PLY property type '" + quote_excerpt(name) + "'");
  return it->second;
}

int ply_size(PlyType t) {
  switch (t) {
    case PlyType::I8: case PlyType::U8: return 1;
    case PlyType::I16: case PlyType::U16: return 2;
    case PlyType::I32: case PlyType::U32: case PlyType::F32: return 4;
    case PlyType::F64: return 8;
  }
  return 0;
}

struct PlyProperty {
  std::string name;
  bool is_list = false;
  PlyType count_type = PlyType::U8;
  PlyType type = PlyType::F32;
};

struct PlyElement {
  std::string name;
  long count = 0;
  std::vector<PlyProperty> properties;
};

class PlyReader {
 public:
  PlyReader(const fs::path& path, const std::string& data, std::size_t pos, int format, int line)
      : path_(path), data_(data), pos_(pos), format_(format), line_(line) {
    if (format_ == 0) tokens_ = tokenize(data_, pos_, line_);
  }

  double read(PlyType t, const char* what) {
    if (format_ == 0) {
      if (tok_ >= tokens_.size()) throw InputError(path_.string() + ": truncated: the file ends inside " + what);
      return parse_double(path_, tokens_[tok_++], what);
    }
    const int n = ply_size(t);
    if (pos_ + n > data_.size()) throw InputError(path_.string() + ": truncated: the file ends inside " + what);
    unsigned char b[8];
    std::memcpy(b, data_.data() + pos_, n);
    pos_ += n;
    if (format_ == 2) std::reverse(b, b + n);  // big endian
    switch (t) {
      case PlyType::I8: { std::int8_t v; std::memcpy(&v, b, 1); return v; }
      case PlyType::U8: { std::uint8_t v; std::memcpy(&v, b, 1); return v; }
      case PlyType::I16: { std::int16_t v; std::memcpy(&v, b, 2); return v; }
      case PlyType::U16: { std::uint16_t v; std::memcpy(&v, b, 2); return v; }
      case PlyType::I32: { std::int32_t v; std::memcpy(&v, b, 4); return v; }
      case PlyType::U32: { std::uint32_t v; std::memcpy(&v, b, 4); return v; }
      case PlyType::F32: { float v; std::memcpy(&v, b, 4); return v; }
      case PlyType::F64: { double v; std::memcpy(&v, b, 8); return v; }
    }
    return 0.0;
  }
  int line() const { return format_ == 0 && tok_ < tokens_.size() ? tokens_[tok_].line : 0; }
  std::size_t tokens_left() const { return tokens_.size() - tok_; }

 private:
  const fs::path& path_;
  const std::string& data_;
  std::size_t pos_;
  int format_;  // 0 ascii, 1 little endian, 2 big endian
  int line_;
  std::vector<Token> tokens_;
  std::size_t tok_ = 0;
};

MeshFile read_ply(const fs::path& path, const std::string& data) {
  std::size_t pos = 0;
  int line_no = 0;
  int format = -1;
  std::vector<PlyElement> elements;
  std::vector<std::string> label_names;
  bool ended = false;
  while (pos < data.size()) {
    const std::size_t eol = data.find('\n', pos);
    std::string line = data.substr(pos, eol == std::string::npos ? std::string::npos : eol - pos);
    pos = eol == std::string::npos ? data.size() : eol + 1;
    ++line_no;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    std::istringstream ls(line);
    std::string word;
    ls >> word;
    if (line_no == 1) {
      if (word != "ply") throw InputError(path.string() + ":1: not a PLY file");
      continue;
    }
    if (word == "format") {
      std::string f;
      ls >> f;
      format = f == "ascii" ? 0 : f == "binary_little_endian" ? 1 : f == "binary_big_endian" ? 2 : -1;
      if (format < 0) throw InputError(path.string() + ":" + std::to_string(line_no) + ": unknown PLY format '" + quote_excerpt(f) + "'");
    } else if (word == "comment") {
      std::string key;
      ls >> key;
      if (key == "graft_label_names") {
        std::string n;
        while (ls >> n) label_names.push_back(n);
        check_label_names(path, line_no, label_names);
      }
    } else if (word == "element") {
      PlyElement e;
      ls >> e.name >> e.count;
      if (!ls || e.count < 0) throw InputError(path.string() + ":" + std::to_string(line_no) + ": bad element line");
      elements.push_back(e);
    } else if (word == "property") {
      if (elements.empty()) throw InputError(path.string() + ":" + std::to_string(line_no) + ": property before any element");
      PlyProperty p;
      std::string t;
      ls >> t;
      if (t == "list") {
        std::string ct, it;
        ls >> ct >> it >> p.name;
        p.is_list = true;
        p.count_type = ply_type(path, ct);
        p.type = ply_type(path, it);
      } else {
        p.type = ply_type(path, t);
        ls >> p.name;
      }
      elements.back().properties.push_back(p);
    } else if (word == "end_header") {
      ended = true;
      break;
    }
  }
  if (!ended) throw InputError(path.string() + ": truncated: no end_header in the PLY header");
  if (format < 0) throw InputError(path.string() + ": the PLY header has no format line");

  // Element counts are checked against what is left of the file before anything is read or
  // allocated for them: every element with a property takes at least one byte (binary) or one
  // number (ascii).
  PlyReader reader(path, data, pos, format, line_no + 1);
  const std::size_t left = format == 0 ? reader.tokens_left() : data.size() - pos;
  long face_count = 0;
  for (const auto& e : elements) {
    if (e.count > 0 && e.properties.empty()) {
      throw InputError(path.string() + ": element '" + quote_excerpt(e.name) + "' has " + std::to_string(e.count) +
                       " entries but no properties");
    }
    if (static_cast<unsigned long>(e.count) > left) {
      throw InputError(path.string() + ": truncated: the header promises " + std::to_string(e.count) + " " +
                       quote_excerpt(e.name) + " elements, but only " + std::to_string(left) +
                       (format == 0 ? " numbers follow it" : " bytes follow it"));
    }
    if (e.name == "face") face_count = e.count;
  }
  // Labels index the header's names, else they are ids that cannot outnumber the faces.
  const long label_limit = label_names.empty() ? std::max(1L, face_count) : static_cast<long>(label_names.size());
  MeshFile file;
  std::vector<int> vertex_label, face_label;
  for (const auto& e : elements) {
    const bool is_vertex = e.name == "vertex", is_face = e.name == "face";
    const long vertex_count = static_cast<long>(file.vertices.size());
    for (long k = 0; k < e.count; ++k) {
      Vec3 p(0, 0, 0);
      std::vector<int> poly;
      int label = Labels::kNone;
      const int line = reader.line();
      const std::string what = e.name + " " + std::to_string(k);
      for (const auto& prop : e.properties) {
        if (prop.is_list) {
          const double count = reader.read(prop.count_type, what.c_str());
          if (!(count >= 0 && count <= 1e6) || count != std::floor(count)) {
            throw InputError(at_line(path, line) + ": " + what + " has a list of size " + format_number(count));
          }
          for (int j = 0; j < static_cast<int>(count); ++j) {
            const double v = reader.read(prop.type, what.c_str());
            if (is_face && (prop.name == "vertex_indices" || prop.name == "vertex_index")) {
              // Checked before the narrowing to int, which is undefined for 1e30 or NaN.
              if (!(v >= 0 && v < static_cast<double>(vertex_count)) || v != std::floor(v)) {
                throw InputError(at_line(path, line) + ": face " + std::to_string(k) + " refers to vertex " +
                                 format_number(v) + ", but the file has " + std::to_string(vertex_count) +
                                 " vertices");
              }
              poly.push_back(static_cast<int>(v));
            }
          }
        } else {
          const double v = reader.read(prop.type, what.c_str());
          if (is_vertex && prop.name == "x") p.x() = v;
          if (is_vertex && prop.name == "y") p.y() = v;
          if (is_vertex && prop.name == "z") p.z() = v;
          if (prop.name == "label" && (is_vertex || is_face)) {
            if (v < 0) throw InputError(at_line(path, line) + ": " + what + " has a negative label");
            if (!(v < static_cast<double>(label_limit)) || v != std::floor(v)) {
              throw InputError(at_line(path, line) + ": " + what + " has label " + format_number(v) +
                               ", out of range (labels are 0.." + std::to_string(label_limit - 1) +
                               (label_names.empty() ? ", at most one per face)" : ", one per name of graft_label_names)"));
            }
            label = static_cast<int>(v);
          }
        }
      }
      if (is_vertex) {
        if (!p.allFinite()) throw InputError(path.string() + ": vertex " + std::to_string(k) + " has a coordinate that is not finite");
        file.vertices.push_back(p);
        vertex_label.push_back(label);
      } else if (is_face) {
        file.polygons.push_back(std::move(poly));
        file.polygon_line.push_back(line);
        face_label.push_back(label);
      }
    }
  }
  check_vertex_indices(path, file);
  auto has_label = [](const PlyElement& e) {
    return std::any_of(e.properties.begin(), e.properties.end(), [](const PlyProperty& p) { return p.name == "label"; });
  };
  const bool face_labels = std::any_of(elements.begin(), elements.end(), [&](const PlyElement& e) { return e.name == "face" && has_label(e); });
  const bool vertex_labels = std::any_of(elements.begin(), elements.end(), [&](const PlyElement& e) { return e.name == "vertex" && has_label(e); });
  if (face_labels || vertex_labels) {
    Labels labels;
    labels.face.resize(file.polygons.size());
    for (std::size_t f = 0; f < file.polygons.size(); ++f) {
      if (face_labels) {
        labels.face[f] = face_label[f];
      } else {
        // A per-vertex label becomes the face's majority label (the first vertex's on a tie).
        std::map<int, int> votes;
        for (int v : file.polygons[f]) ++votes[vertex_label[v]];
        int best = vertex_label[file.polygons[f][0]];
        for (auto [l, c] : votes) if (c > votes[best]) best = l;
        labels.face[f] = best;
      }
    }
    int max_label = -1;
    for (std::size_t f = 0; f < labels.face.size(); ++f) {
      // Each label was range-checked as read; this guards what the vote above made of them.
      if (labels.face[f] < 0) throw InputError(path.string() + ": face " + std::to_string(f) + " has a negative label");
      max_label = std::max(max_label, labels.face[f]);
    }
    for (int l = static_cast<int>(label_names.size()); l <= max_label; ++l) label_names.push_back("label" + std::to_string(l));
    labels.names = label_names;
    file.labels = labels;
  }
  return file;
}

std::string format_double(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.10g", v);
  return buf;
}

}  // namespace

bool is_mesh_file(const fs::path& path) {
  const std::string ext = lower(path.extension().string());
  return ext == ".off" || ext == ".obj" || ext == ".ply" || ext == ".stl";
}

MeshFile read_mesh_file(const fs::path& path) {
  const std::string ext = lower(path.extension().string());
  if (!is_mesh_file(path)) {
    throw InputError(path.string() + ": unknown mesh format '" + ext + "' (use .off, .obj, .ply or .stl)");
  }
  const std::string data = read_all(path);
  if (data.empty()) throw InputError(path.string() + ": the file is empty");
  if (ext == ".off") return read_off(path, data);
  if (ext == ".obj") return read_obj(path, data);
  if (ext == ".ply") return read_ply(path, data);
  return read_stl(path, data);
}

std::optional<fs::path> find_label_file(const fs::path& mesh_path) {
  const fs::path dir = mesh_path.parent_path();
  const std::string stem = mesh_path.stem().string();
  for (const fs::path& candidate : {dir / (stem + "_labels.txt"), dir / (stem + ".seg")}) {
    std::error_code ec;
    if (fs::is_regular_file(candidate, ec)) return candidate;
  }
  return std::nullopt;
}

fs::path psb_labels_path(const fs::path& mesh_path) {
  return mesh_path.parent_path() / (mesh_path.stem().string() + "_labels.txt");
}

Labels read_psb_labels(const fs::path& path, int num_faces) {
  const std::string data = read_all(path);
  std::istringstream in(data);
  std::string line;
  int line_no = 0;
  Labels labels;
  labels.face.assign(num_faces, Labels::kNone);
  std::vector<int> face_line(num_faces, 0);
  std::string pending;  // a label name waiting for its index line
  int pending_line = 0;
  while (std::getline(in, line)) {
    ++line_no;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    const auto tok = tokenize(line, 0, line_no);
    if (tok.empty() && !pending.empty()) {
      // The line after a name is its face line, even when empty: a label with no faces, which
      // carries nothing and is dropped (skipping the blank line instead would read the next
      // label's name as this one's faces).
      pending.clear();
      continue;
    }
    if (tok.empty()) continue;
    if (pending.empty()) {
      if (tok.size() != 1 || std::isdigit(static_cast<unsigned char>(tok[0].text[0]))) {
        throw InputError(path.string() + ":" + std::to_string(line_no) + ": expected a label name, found '" +
                         quote_excerpt(line) + "'");
      }
      pending = std::string(tok[0].text);
      pending_line = line_no;
      check_label_names(path, line_no, {pending});
      continue;
    }
    int label = labels.find(pending);
    if (label == Labels::kNone) {
      label = static_cast<int>(labels.names.size());
      labels.names.push_back(pending);
    }
    for (const Token& t : tok) {
      const long f = parse_long(path, t, "face index");
      if (f < 1 || f > num_faces) {
        throw InputError(path.string() + ":" + std::to_string(line_no) + ": label '" + pending + "' names face " +
                         std::to_string(f) + ", but the mesh has faces 1.." + std::to_string(num_faces));
      }
      if (labels.face[f - 1] != Labels::kNone) {
        throw InputError(path.string() + ":" + std::to_string(line_no) + ": face " + std::to_string(f) + " is labeled twice ('" +
                         labels.names[labels.face[f - 1]] + "' on line " + std::to_string(face_line[f - 1]) + ", '" + pending + "' here)");
      }
      labels.face[f - 1] = label;
      face_line[f - 1] = line_no;
    }
    pending.clear();
  }
  if (!pending.empty()) {
    throw InputError(path.string() + ":" + std::to_string(pending_line) + ": truncated: label '" + pending + "' has no face line");
  }
  std::vector<int> missing;
  for (int f = 0; f < num_faces; ++f) {
    if (labels.face[f] == Labels::kNone) missing.push_back(f + 1);
  }
  if (!missing.empty()) {
    std::string list;
    for (std::size_t k = 0; k < std::min<std::size_t>(missing.size(), 5); ++k) list += " " + std::to_string(missing[k]);
    throw InputError(path.string() + ": " + std::to_string(missing.size()) + " of " + std::to_string(num_faces) +
                     " faces have no label (faces" + list + (missing.size() > 5 ? " ..." : "") +
                     "); does the label file belong to this mesh?");
  }
  return labels;
}

Labels read_seg_labels(const fs::path& path, int num_faces) {
  const std::string data = read_all(path);
  const auto tok = tokenize(data);
  if (static_cast<int>(tok.size()) != num_faces) {
    throw InputError(path.string() + ": " + std::to_string(tok.size()) + " labels for a mesh of " + std::to_string(num_faces) +
                     " faces (a .seg file has one label per face)");
  }
  std::vector<std::string> names;
  const fs::path names_path = fs::path(path.string() + ".names");
  std::error_code ec;
  if (fs::is_regular_file(names_path, ec)) {
    const std::string names_data = read_all(names_path);  // the tokens view into it: keep it alive
    for (const Token& t : tokenize(names_data)) names.emplace_back(t.text);
    check_label_names(names_path, 0, names);
  }
  Labels labels;
  labels.face.resize(num_faces);
  std::map<long, int> index;  // seg value -> label index, used when no names file exists
  for (int f = 0; f < num_faces; ++f) {
    const long v = parse_long(path, tok[f], "label");
    if (!names.empty()) {
      if (v < 0 || v >= static_cast<long>(names.size())) {
        throw InputError(path.string() + ":" + std::to_string(tok[f].line) + ": face " + std::to_string(f + 1) + " has label " +
                         std::to_string(v) + ", but " + names_path.string() + " names labels 0.." + std::to_string(names.size() - 1));
      }
      labels.face[f] = static_cast<int>(v);
    } else {
      index.emplace(v, 0);
    }
  }
  if (names.empty()) {
    int k = 0;
    for (auto& [value, id] : index) {
      id = k++;
      names.push_back("label" + std::to_string(value));
    }
    for (int f = 0; f < num_faces; ++f) labels.face[f] = index[std::strtol(std::string(tok[f].text).c_str(), nullptr, 10)];
  }
  labels.names = names;
  return labels;
}

Labels read_labels(const fs::path& path, int num_faces) {
  if (lower(path.extension().string()) == ".seg") return read_seg_labels(path, num_faces);
  return read_psb_labels(path, num_faces);
}

Mesh load_mesh(const fs::path& path, const LoadOptions& options) {
  MeshFile file = read_mesh_file(path);
  const std::string origin = path.string();
  std::vector<std::string> warnings;

  std::optional<Labels> labels = file.labels;
  if (options.labels) {
    labels = read_labels(*options.labels, static_cast<int>(file.polygons.size()));
  } else if (options.load_labels && !labels) {
    if (auto found = find_label_file(path)) labels = read_labels(*found, static_cast<int>(file.polygons.size()));
  }
  if (options.require_labels && !labels) {
    throw InputError(origin + ": no labels (looked for " + psb_labels_path(path).filename().string() + ", " +
                     path.stem().string() + ".seg and a PLY label property)");
  }

  // Fan-triangulate polygons; drop faces that repeat a vertex (they have no area and no
  // orientation, and OpenMesh cannot hold them).
  Surface surface;
  surface.vertices = std::move(file.vertices);
  std::vector<int> face_label;
  int polygons = 0, dropped = 0;
  for (std::size_t f = 0; f < file.polygons.size(); ++f) {
    const auto& poly = file.polygons[f];
    if (poly.size() > 3) ++polygons;
    for (std::size_t k = 1; k + 1 < poly.size(); ++k) {
      const Tri t{poly[0], poly[k], poly[k + 1]};
      if (t[0] == t[1] || t[1] == t[2] || t[0] == t[2]) {
        ++dropped;
        continue;
      }
      surface.faces.push_back(t);
      face_label.push_back(labels ? labels->face[f] : Labels::kNone);
    }
  }
  if (polygons) warnings.push_back(std::to_string(polygons) + " polygons with more than 3 sides were triangulated");
  if (dropped) warnings.push_back(std::to_string(dropped) + " faces that repeat a vertex were removed");
  if (surface.faces.empty()) throw InputError(origin + ": the mesh has no faces");

  // Remove isolated vertices: geodesic solvers (CGAL's among them) fail on them.
  std::vector<int> remap(surface.vertices.size(), -1);
  for (const Tri& t : surface.faces) for (int v : t) remap[v] = 0;
  int kept = 0;
  for (int& r : remap) r = r == 0 ? kept++ : -1;
  const int isolated = static_cast<int>(surface.vertices.size()) - kept;
  if (isolated > 0) {
    std::vector<Vec3> vertices;
    vertices.reserve(kept);
    for (std::size_t v = 0; v < remap.size(); ++v) if (remap[v] >= 0) vertices.push_back(surface.vertices[v]);
    surface.vertices = std::move(vertices);
    for (Tri& t : surface.faces) for (int& v : t) v = remap[v];
    warnings.push_back(std::to_string(isolated) + " isolated vertices were removed (vertex indices refer to the repaired mesh)");
  }

  Mesh mesh = Mesh::from_surface(surface, origin);
  if (labels) {
    Labels l;
    l.names = labels->names;
    l.face = std::move(face_label);
    mesh.set_labels(l);
  }
  int degenerate = 0;
  for (auto fh : mesh.tri().faces()) if (mesh.tri().calc_face_area(fh) <= 1e-14) ++degenerate;
  if (degenerate) warnings.push_back(std::to_string(degenerate) + " faces have zero area");
  const auto loops = boundary_loops(mesh);
  if (!loops.empty()) warnings.push_back("the mesh has " + std::to_string(loops.size()) + " boundary loops (holes or open borders)");
  const int components = connected_components(mesh).count;
  if (components > 1) warnings.push_back("the mesh has " + std::to_string(components) + " connected components");
  for (const auto& w : warnings) spdlog::warn("{}: {}", origin, w);
  mesh.warnings = std::move(warnings);
  return mesh;
}

namespace {

// The atomic write of a mesh file; `s` must outlive it.
AtomicWrite mesh_write(const Mesh& mesh, const Surface& s, const fs::path& path) {
  const std::string ext = lower(path.extension().string());
  if (ext == ".off" || ext == ".obj") {
    return {path, [&s, ext](std::ostream& out) {
      std::string buf;
      buf.reserve(s.vertices.size() * 40 + s.faces.size() * 24);
      if (ext == ".off") {
        buf += "OFF\n" + std::to_string(s.num_vertices()) + " " + std::to_string(s.num_faces()) + " 0\n";
      }
      const char* vp = ext == ".off" ? "" : "v ";
      for (const Vec3& p : s.vertices) {
        buf += vp + format_double(p.x()) + " " + format_double(p.y()) + " " + format_double(p.z()) + "\n";
      }
      const int base = ext == ".off" ? 0 : 1;
      const char* fp = ext == ".off" ? "3 " : "f ";
      for (const Tri& t : s.faces) {
        buf += fp + std::to_string(t[0] + base) + " " + std::to_string(t[1] + base) + " " + std::to_string(t[2] + base) + "\n";
      }
      out << buf;
    }};
  } else if (ext == ".ply") {
    return {path, [&mesh, &s](std::ostream& out) {
      const bool labeled = mesh.has_labels();
      out << "ply\nformat ascii 1.0\ncomment written by graft\n";
      if (labeled) {
        out << "comment graft_label_names";
        for (const auto& n : mesh.label_names()) out << " " << n;
        out << "\n";
      }
      out << "element vertex " << s.num_vertices() << "\nproperty double x\nproperty double y\nproperty double z\n";
      out << "element face " << s.num_faces() << "\nproperty list uchar int vertex_indices\n";
      if (labeled) out << "property int label\n";
      out << "end_header\n";
      for (const Vec3& p : s.vertices) out << format_double(p.x()) << " " << format_double(p.y()) << " " << format_double(p.z()) << "\n";
      for (int f = 0; f < s.num_faces(); ++f) {
        out << "3 " << s.faces[f][0] << " " << s.faces[f][1] << " " << s.faces[f][2];
        if (labeled) out << " " << std::max(0, mesh.face_label(f));
        out << "\n";
      }
    }};
  } else if (ext == ".stl") {
    return {path, [&s](std::ostream& out) {
      char header[80] = "binary STL written by graft";
      out.write(header, 80);
      const std::uint32_t n = static_cast<std::uint32_t>(s.num_faces());
      out.write(reinterpret_cast<const char*>(&n), 4);
      for (const Tri& t : s.faces) {
        const Vec3 nrm = (s.vertices[t[1]] - s.vertices[t[0]]).cross(s.vertices[t[2]] - s.vertices[t[0]]).normalized();
        float rec[12];
        for (int k = 0; k < 3; ++k) rec[k] = static_cast<float>(nrm[k]);
        for (int c = 0; c < 3; ++c) for (int k = 0; k < 3; ++k) rec[3 + 3 * c + k] = static_cast<float>(s.vertices[t[c]][k]);
        out.write(reinterpret_cast<const char*>(rec), sizeof rec);
        const std::uint16_t attr = 0;
        out.write(reinterpret_cast<const char*>(&attr), 2);
      }
    }, /*binary=*/true};
  }
  throw InputError(path.string() + ": unknown mesh format '" + ext + "' (use .off, .obj, .ply or .stl)");
}

std::string psb_labels_text(const Labels& labels) {
  std::vector<std::vector<int>> faces(labels.names.size());
  for (std::size_t f = 0; f < labels.face.size(); ++f) {
    if (labels.face[f] >= 0) faces[labels.face[f]].push_back(static_cast<int>(f) + 1);
  }
  std::string text;
  for (std::size_t l = 0; l < labels.names.size(); ++l) {
    if (faces[l].empty()) continue;
    text += labels.names[l] + "\r\n";
    for (std::size_t k = 0; k < faces[l].size(); ++k) text += (k ? " " : "") + std::to_string(faces[l][k]);
    text += "\r\n";
  }
  return text;
}

}  // namespace

void save_mesh(const Mesh& mesh, const fs::path& path) {
  const Surface s = mesh.to_surface();
  write_files_atomically({mesh_write(mesh, s, path)});
}

void save_psb_labels(const Labels& labels, const fs::path& path) { write_text_atomically(path, psb_labels_text(labels)); }

void save_mesh_and_labels(const Mesh& mesh, const fs::path& path) {
  if (!mesh.has_labels()) return save_mesh(mesh, path);
  const Surface s = mesh.to_surface();
  const std::string text = psb_labels_text(mesh.labels());
  // Labels first, the mesh last: a reader finds the mesh only once its labels are in place.
  write_files_atomically({{psb_labels_path(path), [&text](std::ostream& out) { out << text; }, false},
                          mesh_write(mesh, s, path)});
}

std::vector<int> read_selection(const fs::path& path, int num_vertices) {
  const std::string data = read_all(path);
  // A UTF-8 byte order mark, as some editors write, is not an index.
  const std::size_t start = data.compare(0, 3, "\xEF\xBB\xBF") == 0 ? 3 : 0;
  std::vector<int> out;
  int last_line = 0;
  for (const Token& t : tokenize(data, start)) {
    if (t.line == last_line) {
      throw InputError(path.string() + ":" + std::to_string(t.line) +
                       ": more than one value on the line (a selection file has one vertex index per line)");
    }
    last_line = t.line;
    const long v = parse_long(path, t, "vertex index");
    if (v < 0 || v >= num_vertices) {
      throw InputError(path.string() + ":" + std::to_string(t.line) + ": vertex index " + std::to_string(v) +
                       " is out of range (the mesh has vertices 0.." + std::to_string(num_vertices - 1) + ")");
    }
    out.push_back(static_cast<int>(v));
  }
  if (out.empty()) throw InputError(path.string() + ": the selection is empty (no vertex index in the file)");
  std::sort(out.begin(), out.end());
  out.erase(std::unique(out.begin(), out.end()), out.end());
  return out;
}

void save_selection(const std::vector<int>& vertices, const fs::path& path) {
  std::string text;
  for (int v : vertices) text += std::to_string(v) + "\n";
  write_text_atomically(path, text);
}

}  // namespace graft
