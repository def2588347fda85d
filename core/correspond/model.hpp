#pragma once
// A trained correspondence model and its file.
//
// File (little-endian, written atomically):
//   "GRAFTCOR"             8 bytes, the format
//   version                uint32 (kCorrespondModelVersion)
//   header length          uint64, then the header: UTF-8 JSON with the network's shape (and
//                          architecture, version 2), the features, the label names, the
//                          reference mesh (vertices, faces, name), the training recipe and its
//                          last losses, per weight tensor its name and shape, in file order, and
//                          (version 2, checkpoints) the optimizer's tensors the same way
//   weights                float32, each tensor row-major, in the header's order, then the
//                          optimizer's tensors
//   checksum               uint64, FNV-1a of every byte before it
// Version 1 (single scale, no optimizer state) is still read. A truncated file, another format
// or version, a bad checksum, a network shape no network has, weight tensors other than that
// shape's, or a header that does not match the weights' size is refused with one message naming
// the file.
#include <nlohmann/json.hpp>

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "core/correspond/features.hpp"
#include "core/correspond/network.hpp"
#include "core/mesh/surface.hpp"

namespace graft::correspond {

namespace fs = std::filesystem;

inline constexpr const char* kCorrespondModelMagic = "GRAFTCOR";
inline constexpr std::uint32_t kCorrespondModelVersion = 2;

struct CorrespondModel {
  NetShape shape;
  FeatureKind features = FeatureKind::Labels;
  std::vector<std::string> label_names;  // the Labels features' dimensions, in order
  int neighbours = 6;                    // k of the input graph (the paper's 6)
  Surface reference;                     // the mesh whose vertices are the classes
  std::string reference_name;
  nlohmann::json training;  // recipe, steps done, last losses (free-form)
  std::vector<NamedTensor> weights;
  std::vector<NamedTensor> optimizer;  // Adam's state (checkpoints); empty in a finished model
};

void save_correspond_model(const CorrespondModel& model, const fs::path& path);
CorrespondModel load_correspond_model(const fs::path& path);

// FNV-1a, 64 bits (the file's checksum).
std::uint64_t fnv1a64(const void* data, std::size_t size, std::uint64_t hash = 1469598103934665603ull);

}  // namespace graft::correspond
