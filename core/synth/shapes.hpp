#pragma once
// Simple closed test shapes for benchmarks and tests (the creatures are in creature.hpp).
#include "core/mesh/surface.hpp"

namespace graft::synth {

// A torus around +Y (ring radius 1, tube radius 0.35 with small bumps), an nu x nv grid of
// quads split in two: 2 nu nv triangles, closed, counter-clockwise seen from outside. Vertex
// (i, j) is i * nv + j: i around the ring, j around the tube.
Surface bumpy_torus(int nu, int nv);

}  // namespace graft::synth
