#pragma once
// Learned labeling (van Kaick et al. 2011, "Prior Knowledge for Part Correspondence", Sec. 4-5),
// all of it: the model (model_types.hpp), training it (train.hpp), labeling a mesh with it
// (apply.hpp) and its file (model_file.hpp).
#include "core/label/apply.hpp"
#include "core/label/model_file.hpp"
#include "core/label/model_types.hpp"
#include "core/label/train.hpp"
