#pragma once
// An RGBA8 image in memory, rows top to bottom, and its PNG file form.
#include <cstdint>
#include <filesystem>
#include <vector>

namespace graft::render {

struct Image {
  int width = 0;
  int height = 0;
  std::vector<std::uint8_t> rgba;  // width * height * 4, first row is the top of the picture

  std::uint8_t* pixel(int x, int y) { return &rgba[(static_cast<std::size_t>(y) * width + x) * 4]; }
  const std::uint8_t* pixel(int x, int y) const { return &rgba[(static_cast<std::size_t>(y) * width + x) * 4]; }
};

// Writes a PNG atomically (temporary file, then rename). Throws InputError on failure.
void write_png(const Image& image, const std::filesystem::path& path);

// Reads a PNG (any channel count, converted to RGBA). Throws InputError naming the file.
Image read_png(const std::filesystem::path& path);

// Reverses the row order in place (glReadPixels rows start at the bottom).
void flip_rows(Image& image);

}  // namespace graft::render
