#pragma once
// What the mesh and label readers of core/mesh/io*.cpp share: tokens that keep their line,
// numbers parsed with the file and line in the message, the checks every format's result goes
// through, and the readers of each format (read_mesh_file picks one by extension).
#include <cstddef>
#include <string>
#include <string_view>
#include <vector>

#include "core/mesh/io.hpp"

namespace graft::io_detail {

std::string lower(std::string s);
std::string read_all(const fs::path& path);  // a regular file's bytes (FIFOs and folders refused)
std::string at_line(const fs::path& path, int line);

// A token of a text file with the line it came from.
struct Token {
  std::string_view text;
  int line;
};

// Splits text into whitespace-separated tokens, dropping `#` comments.
std::vector<Token> tokenize(const std::string& data, std::size_t start = 0, int first_line = 1);
double parse_double(const fs::path& path, const Token& t, const char* what);
long parse_long(const fs::path& path, const Token& t, const char* what);
// A number read from a file, for a message: integers as integers, anything else as %g.
std::string format_number(double v);
// Label names are echoed into JSON, CSV headers, the window and messages: they must be printable
// UTF-8, and distinct (labels are matched by name, case-insensitively).
void check_label_names(const fs::path& path, int line, const std::vector<std::string>& names);
// Every face has at least 3 vertices, each an index into the file's vertices.
void check_vertex_indices(const fs::path& path, const MeshFile& file);

MeshFile read_off(const fs::path& path, const std::string& data);
MeshFile read_obj(const fs::path& path, const std::string& data);
MeshFile read_stl(const fs::path& path, const std::string& data);  // binary or ASCII
MeshFile read_ply(const fs::path& path, const std::string& data);  // ASCII or binary, either endianness

}  // namespace graft::io_detail
