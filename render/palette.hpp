#pragma once
// Colors with a fixed meaning on screen: the label palette and the overlay colors.
#include <string>

#include "render/mesh_data.hpp"

namespace graft::render {

// Soft, mutually distinct colors for palette entry k (0-based; < 0: kUnlabeledColor). The first
// 12 are hand-picked; after that hues follow the golden angle at the same softness.
Rgb8 label_color(int k);

// The color of the label called `name` (case-insensitive): the same on every mesh, whatever the
// label's position in its mesh's label file, so that a color means a part. The part names of the
// PSB categories and of the generated creatures have fixed entries of the 12 hand-picked colors,
// distinct within every category; other names get one from a hash of the name.
Rgb8 label_color(const std::string& name);

// The color of faces or vertices without a label.
inline constexpr Rgb8 kUnlabeledColor{205, 205, 200};
// The default mesh color when nothing else is chosen: a light warm clay.
inline constexpr Rgb8 kClayColor{214, 206, 194};
// Overlays: bright and saturated so that they stand out of the soft label palette.
inline constexpr Rgba8 kSelectionOverlay{255, 64, 32, 220};
inline constexpr Rgba8 kRetrievedOverlay{240, 0, 210, 235};  // magenta: no label color is near it

// "#rrggbb" or "rrggbb" -> color; throws InputError naming the text otherwise.
Rgb8 parse_hex_color(const std::string& text);

}  // namespace graft::render
