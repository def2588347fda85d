#pragma once
// Small generated meshes for tests, so that tests need no files.
#include "core/mesh/surface.hpp"

namespace graft::test {

// A unit-radius icosphere centered at the origin: 10 * 4^subdivisions + 2 vertices.
Surface icosphere(int subdivisions);

}  // namespace graft::test
