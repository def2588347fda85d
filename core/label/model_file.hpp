#pragma once
// The model file: versioned JSON, written atomically. What each version holds and how older
// files are read is docs/MODEL_FORMAT.md; the upgrade of an older file to the current version
// happens in one place (model_file.cpp), so that everything else sees the current version only.
#include <filesystem>

#include "core/label/model_types.hpp"

namespace graft::label {

namespace fs = std::filesystem;

inline constexpr const char* kModelFormat = "graft-label-model";
inline constexpr int kModelVersion = 5;  // the version save_model writes (docs/MODEL_FORMAT.md)

// Versioned, atomic. load_model throws InputError naming the file for an unreadable or corrupt
// file, another format or another version.
void save_model(const Model& model, const fs::path& path);
Model load_model(const fs::path& path);

}  // namespace graft::label
