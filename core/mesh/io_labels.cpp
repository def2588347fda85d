// Label files beside a mesh: PSB `_labels.txt` and `.seg` (one label per face line).
#include "core/mesh/io.hpp"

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

#include "core/mesh/io_detail.hpp"
#include "core/util/error.hpp"
#include "core/util/text.hpp"

namespace graft {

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
  const std::string data = io_detail::read_all(path);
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
    const auto tok = io_detail::tokenize(line, 0, line_no);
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
      io_detail::check_label_names(path, line_no, {pending});
      continue;
    }
    int label = labels.find(pending);
    if (label == Labels::kNone) {
      label = static_cast<int>(labels.names.size());
      labels.names.push_back(pending);
    }
    for (const io_detail::Token& t : tok) {
      const long f = io_detail::parse_long(path, t, "face index");
      if (f < 1 || f > num_faces) {
        throw InputError(path.string() + ":" + std::to_string(line_no) + ": label '" + pending + "' names face " +
                         std::to_string(f) + ", but the mesh has faces 1.." + std::to_string(num_faces));
      }
      if (labels.face[f - 1] != Labels::kNone) {
        throw InputError(path.string() + ":" + std::to_string(line_no) + ": face " + std::to_string(f) +
                         " is labeled twice ('" + labels.names[labels.face[f - 1]] + "' on line " +
                         std::to_string(face_line[f - 1]) + ", '" + pending + "' here)");
      }
      labels.face[f - 1] = label;
      face_line[f - 1] = line_no;
    }
    pending.clear();
  }
  if (!pending.empty()) {
    throw InputError(path.string() + ":" + std::to_string(pending_line) + ": truncated: label '" + pending +
                     "' has no face line");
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
  const std::string data = io_detail::read_all(path);
  const auto tok = io_detail::tokenize(data);
  if (static_cast<int>(tok.size()) != num_faces) {
    throw InputError(path.string() + ": " + std::to_string(tok.size()) + " labels for a mesh of " +
                     std::to_string(num_faces) + " faces (a .seg file has one label per face)");
  }
  std::vector<std::string> names;
  const fs::path names_path = fs::path(path.string() + ".names");
  std::error_code ec;
  if (fs::is_regular_file(names_path, ec)) {
    const std::string names_data = io_detail::read_all(names_path);  // the tokens view into it: keep it alive
    for (const io_detail::Token& t : io_detail::tokenize(names_data)) names.emplace_back(t.text);
    io_detail::check_label_names(names_path, 0, names);
  }
  Labels labels;
  labels.face.resize(num_faces);
  std::map<long, int> index;  // seg value -> label index, used when no names file exists
  for (int f = 0; f < num_faces; ++f) {
    const long v = io_detail::parse_long(path, tok[f], "label");
    if (!names.empty()) {
      if (v < 0 || v >= static_cast<long>(names.size())) {
        throw InputError(path.string() + ":" + std::to_string(tok[f].line) + ": face " + std::to_string(f + 1) +
                         " has label " + std::to_string(v) + ", but " + names_path.string() + " names labels 0.." +
                         std::to_string(names.size() - 1));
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
    for (int f = 0; f < num_faces; ++f)
      labels.face[f] = index[std::strtol(std::string(tok[f].text).c_str(), nullptr, 10)];
  }
  labels.names = names;
  return labels;
}

Labels read_labels(const fs::path& path, int num_faces) {
  if (io_detail::lower(path.extension().string()) == ".seg") return read_seg_labels(path, num_faces);
  return read_psb_labels(path, num_faces);
}

}  // namespace graft
