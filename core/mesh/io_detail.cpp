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
#include "core/util/read_file.hpp"
#include "core/util/text.hpp"

namespace graft::io_detail {

std::string lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return s;
}

std::string read_all(const fs::path& path) { return read_regular_file(path); }

std::string at_line(const fs::path& path, int line) {
  return path.string() + (line > 0 ? ":" + std::to_string(line) : "");
}

std::vector<Token> tokenize(const std::string& data, std::size_t start, int first_line) {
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

std::string format_number(double v) {
  char buf[32];
  if (v == std::floor(v) && std::fabs(v) < 1e15) {
    std::snprintf(buf, sizeof buf, "%.0f", v);
  } else {
    std::snprintf(buf, sizeof buf, "%g", v);
  }
  return buf;
}

void check_label_names(const fs::path& path, int line, const std::vector<std::string>& names) {
  std::set<std::string> seen;
  for (const auto& n : names) {
    if (!is_printable_utf8(n)) {
      throw InputError(at_line(path, line) + ": label name '" + quote_excerpt(n) + "' is not printable UTF-8 text");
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

}  // namespace graft::io_detail
