// The PLY reader: ASCII and binary, either endianness, any property order.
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

namespace graft::io_detail {
namespace {

// ------------------------------------------------------------------ PLY
enum class PlyType { I8, U8, I16, U16, I32, U32, F32, F64 };

PlyType ply_type(const fs::path& path, const std::string& name) {
  static const std::map<std::string, PlyType> types = {
      {"char", PlyType::I8},   {"int8", PlyType::I8},     {"uchar", PlyType::U8},   {"uint8", PlyType::U8},
      {"short", PlyType::I16}, {"int16", PlyType::I16},   {"ushort", PlyType::U16}, {"uint16", PlyType::U16},
      {"int", PlyType::I32},   {"int32", PlyType::I32},   {"uint", PlyType::U32},   {"uint32", PlyType::U32},
      {"float", PlyType::F32}, {"float32", PlyType::F32}, {"double", PlyType::F64}, {"float64", PlyType::F64}};
  auto it = types.find(name);
  if (it == types.end()) throw InputError(path.string() + ": unknown PLY property type '" + quote_excerpt(name) + "'");
  return it->second;
}

int ply_size(PlyType t) {
  switch (t) {
    case PlyType::I8:
    case PlyType::U8:
      return 1;
    case PlyType::I16:
    case PlyType::U16:
      return 2;
    case PlyType::I32:
    case PlyType::U32:
    case PlyType::F32:
      return 4;
    case PlyType::F64:
      return 8;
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
      case PlyType::I8: {
        std::int8_t v;
        std::memcpy(&v, b, 1);
        return v;
      }
      case PlyType::U8: {
        std::uint8_t v;
        std::memcpy(&v, b, 1);
        return v;
      }
      case PlyType::I16: {
        std::int16_t v;
        std::memcpy(&v, b, 2);
        return v;
      }
      case PlyType::U16: {
        std::uint16_t v;
        std::memcpy(&v, b, 2);
        return v;
      }
      case PlyType::I32: {
        std::int32_t v;
        std::memcpy(&v, b, 4);
        return v;
      }
      case PlyType::U32: {
        std::uint32_t v;
        std::memcpy(&v, b, 4);
        return v;
      }
      case PlyType::F32: {
        float v;
        std::memcpy(&v, b, 4);
        return v;
      }
      case PlyType::F64: {
        double v;
        std::memcpy(&v, b, 8);
        return v;
      }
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

// What the header says; `body` is the offset of the first byte after end_header.
struct PlyHeader {
  int format = -1;  // 0 ascii, 1 little endian, 2 big endian
  std::vector<PlyElement> elements;
  std::vector<std::string> label_names;
  std::size_t body = 0;
  int lines = 0;
};

PlyHeader read_ply_header(const fs::path& path, const std::string& data) {
  PlyHeader h;
  std::size_t pos = 0;
  int line_no = 0;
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
      h.format = f == "ascii" ? 0 : f == "binary_little_endian" ? 1 : f == "binary_big_endian" ? 2 : -1;
      if (h.format < 0)
        throw InputError(path.string() + ":" + std::to_string(line_no) + ": unknown PLY format '" + quote_excerpt(f) +
                         "'");
    } else if (word == "comment") {
      std::string key;
      ls >> key;
      if (key == "graft_label_names") {
        std::string n;
        while (ls >> n) h.label_names.push_back(n);
        check_label_names(path, line_no, h.label_names);
      }
    } else if (word == "element") {
      PlyElement e;
      ls >> e.name >> e.count;
      if (!ls || e.count < 0) throw InputError(path.string() + ":" + std::to_string(line_no) + ": bad element line");
      h.elements.push_back(e);
    } else if (word == "property") {
      if (h.elements.empty())
        throw InputError(path.string() + ":" + std::to_string(line_no) + ": property before any element");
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
      h.elements.back().properties.push_back(p);
    } else if (word == "end_header") {
      ended = true;
      break;
    }
  }
  if (!ended) throw InputError(path.string() + ": truncated: no end_header in the PLY header");
  if (h.format < 0) throw InputError(path.string() + ": the PLY header has no format line");
  h.body = pos;
  h.lines = line_no;
  return h;
}

// Element counts are checked against what is left of the file before anything is read or
// allocated for them: every element with a property takes at least one byte (binary) or one
// number (ascii). Returns the number of faces the header promises.
long check_ply_counts(const fs::path& path, const PlyHeader& h, std::size_t left) {
  long face_count = 0;
  for (const auto& e : h.elements) {
    if (e.count > 0 && e.properties.empty()) {
      throw InputError(path.string() + ": element '" + quote_excerpt(e.name) + "' has " + std::to_string(e.count) +
                       " entries but no properties");
    }
    if (static_cast<unsigned long>(e.count) > left) {
      throw InputError(path.string() + ": truncated: the header promises " + std::to_string(e.count) + " " +
                       quote_excerpt(e.name) + " elements, but only " + std::to_string(left) +
                       (h.format == 0 ? " numbers follow it" : " bytes follow it"));
    }
    if (e.name == "face") face_count = e.count;
  }
  return face_count;
}

// The label each vertex and face of the body carries (Labels::kNone where it has none).
struct PlyBodyLabels {
  std::vector<int> vertex, face;
};

PlyBodyLabels read_ply_body(const fs::path& path, const PlyHeader& h, PlyReader& reader, long label_limit,
                            MeshFile& file) {
  PlyBodyLabels labels;
  for (const auto& e : h.elements) {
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
                                 format_number(v) + ", but the file has " + std::to_string(vertex_count) + " vertices");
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
              throw InputError(
                  at_line(path, line) + ": " + what + " has label " + format_number(v) +
                  ", out of range (labels are 0.." + std::to_string(label_limit - 1) +
                  (h.label_names.empty() ? ", at most one per face)" : ", one per name of graft_label_names)"));
            }
            label = static_cast<int>(v);
          }
        }
      }
      if (is_vertex) {
        if (!p.allFinite())
          throw InputError(path.string() + ": vertex " + std::to_string(k) + " has a coordinate that is not finite");
        file.vertices.push_back(p);
        labels.vertex.push_back(label);
      } else if (is_face) {
        file.polygons.push_back(std::move(poly));
        file.polygon_line.push_back(line);
        labels.face.push_back(label);
      }
    }
  }
  return labels;
}

// Face labels from the file's face labels, or else from its vertex labels; none if it has neither.
void attach_ply_labels(const fs::path& path, const PlyHeader& h, const PlyBodyLabels& body, MeshFile& file) {
  auto has_label = [](const PlyElement& e) {
    return std::any_of(e.properties.begin(), e.properties.end(),
                       [](const PlyProperty& p) { return p.name == "label"; });
  };
  const bool face_labels = std::any_of(h.elements.begin(), h.elements.end(),
                                       [&](const PlyElement& e) { return e.name == "face" && has_label(e); });
  const bool vertex_labels = std::any_of(h.elements.begin(), h.elements.end(),
                                         [&](const PlyElement& e) { return e.name == "vertex" && has_label(e); });
  if (!face_labels && !vertex_labels) return;
  Labels labels;
  labels.face.resize(file.polygons.size());
  for (std::size_t f = 0; f < file.polygons.size(); ++f) {
    if (face_labels) {
      labels.face[f] = body.face[f];
    } else {
      // A per-vertex label becomes the face's majority label (the first vertex's on a tie).
      std::map<int, int> votes;
      for (int v : file.polygons[f]) ++votes[body.vertex[v]];
      int best = body.vertex[file.polygons[f][0]];
      for (auto [l, c] : votes)
        if (c > votes[best]) best = l;
      labels.face[f] = best;
    }
  }
  int max_label = -1;
  for (std::size_t f = 0; f < labels.face.size(); ++f) {
    // Each label was range-checked as read; this guards what the vote above made of them.
    if (labels.face[f] < 0) throw InputError(path.string() + ": face " + std::to_string(f) + " has a negative label");
    max_label = std::max(max_label, labels.face[f]);
  }
  labels.names = h.label_names;
  for (int l = static_cast<int>(labels.names.size()); l <= max_label; ++l)
    labels.names.push_back("label" + std::to_string(l));
  file.labels = labels;
}

}  // namespace

MeshFile read_ply(const fs::path& path, const std::string& data) {
  const PlyHeader h = read_ply_header(path, data);
  PlyReader reader(path, data, h.body, h.format, h.lines + 1);
  const long face_count = check_ply_counts(path, h, h.format == 0 ? reader.tokens_left() : data.size() - h.body);
  // Labels index the header's names, else they are ids that cannot outnumber the faces.
  const long label_limit = h.label_names.empty() ? std::max(1L, face_count) : static_cast<long>(h.label_names.size());
  MeshFile file;
  const PlyBodyLabels body = read_ply_body(path, h, reader, label_limit, file);
  check_vertex_indices(path, file);
  attach_ply_labels(path, h, body, file);
  return file;
}

}  // namespace graft::io_detail
