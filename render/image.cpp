#include "render/image.hpp"

#include <stb/stb_image.h>
#include <stb/stb_image_write.h>

#include <algorithm>
#include <string>

#include "core/util/atomic_file.hpp"
#include "core/util/error.hpp"

namespace graft::render {

void write_png(const Image& image, const std::filesystem::path& path) {
  std::vector<char> png;
  auto append = [](void* context, void* data, int size) {
    auto* buffer = static_cast<std::vector<char>*>(context);
    buffer->insert(buffer->end(), static_cast<char*>(data), static_cast<char*>(data) + size);
  };
  if (!stbi_write_png_to_func(append, &png, image.width, image.height, 4, image.rgba.data(), image.width * 4)) {
    throw InputError("cannot encode PNG for " + path.string());
  }
  write_file_atomically(
      path, [&](std::ostream& out) { out.write(png.data(), static_cast<std::streamsize>(png.size())); },
      /*binary=*/true);
}

Image read_png(const std::filesystem::path& path) {
  int w = 0, h = 0, channels = 0;
  unsigned char* data = stbi_load(path.c_str(), &w, &h, &channels, 4);
  if (!data) {
    throw InputError("cannot read image " + path.string() + ": " + stbi_failure_reason());
  }
  Image image;
  image.width = w;
  image.height = h;
  image.rgba.assign(data, data + static_cast<std::size_t>(w) * h * 4);
  stbi_image_free(data);
  return image;
}

void flip_rows(Image& image) {
  const std::size_t row = static_cast<std::size_t>(image.width) * 4;
  for (int y = 0; y < image.height / 2; ++y) {
    std::swap_ranges(image.rgba.begin() + y * row, image.rgba.begin() + (y + 1) * row,
                     image.rgba.begin() + (image.height - 1 - y) * row);
  }
}

}  // namespace graft::render
