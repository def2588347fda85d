#include "tests/support/golden.hpp"

#include <algorithm>
#include <cstdlib>
#include <cstring>

namespace graft::test {
namespace {

// Pixels of `a` with no close pixel in `b`; updates max_difference.
long unmatched(const render::Image& a, const render::Image& b, const CompareOptions& o, int& max_difference) {
  long bad = 0;
  for (int y = 0; y < a.height; ++y) {
    for (int x = 0; x < a.width; ++x) {
      const std::uint8_t* pa = a.pixel(x, y);
      int best = 256;
      for (int dy = -o.shift; dy <= o.shift && best > o.channel_tolerance; ++dy) {
        for (int dx = -o.shift; dx <= o.shift && best > o.channel_tolerance; ++dx) {
          const int bx = x + dx, by = y + dy;
          if (bx < 0 || by < 0 || bx >= b.width || by >= b.height) continue;
          const std::uint8_t* pb = b.pixel(bx, by);
          int d = 0;
          for (int c = 0; c < 4; ++c) d = std::max(d, std::abs(int(pa[c]) - int(pb[c])));
          best = std::min(best, d);
        }
      }
      if (best > o.channel_tolerance) {
        ++bad;
        max_difference = std::max(max_difference, std::min(best, 255));
      }
    }
  }
  return bad;
}

}  // namespace

ImageDiff compare_images(const render::Image& a, const render::Image& b, const CompareOptions& options) {
  ImageDiff diff;
  diff.same_size = a.width == b.width && a.height == b.height;
  diff.total_pixels = 2L * a.width * a.height;
  if (!diff.same_size) {
    diff.bad_pixels = diff.total_pixels;
    return diff;
  }
  diff.bad_pixels = unmatched(a, b, options, diff.max_difference) + unmatched(b, a, options, diff.max_difference);
  return diff;
}

bool images_match(const render::Image& a, const render::Image& b, const CompareOptions& options) {
  const ImageDiff diff = compare_images(a, b, options);
  return diff.same_size && diff.bad_fraction() <= options.max_bad_fraction;
}

std::filesystem::path golden_path(const std::string& name) {
  return std::filesystem::path(GRAFT_SOURCE_DIR) / "assets" / "golden" / (name + ".png");
}

std::string check_golden(const render::Image& actual, const std::string& name, const CompareOptions& options) {
  const auto path = golden_path(name);
  const char* update = std::getenv("GRAFT_UPDATE_GOLDEN");
  if (update && std::strcmp(update, "1") == 0) {
    std::filesystem::create_directories(path.parent_path());
    render::write_png(actual, path);
    return {};
  }
  if (!std::filesystem::exists(path)) {
    return "golden image " + path.string() + " is missing; regenerate with GRAFT_UPDATE_GOLDEN=1";
  }
  const render::Image golden = render::read_png(path);
  const ImageDiff diff = compare_images(actual, golden, options);
  if (diff.same_size && diff.bad_fraction() <= options.max_bad_fraction) return {};
  const auto actual_path = std::filesystem::temp_directory_path() / ("graft_actual_" + name + ".png");
  render::write_png(actual, actual_path);
  return "picture differs from " + path.string() + ": " + std::to_string(diff.bad_pixels) + " of " +
         std::to_string(diff.total_pixels) + " pixels unmatched (max difference " +
         std::to_string(diff.max_difference) + (diff.same_size ? "" : ", sizes differ") + "); actual written to " +
         actual_path.string() + ". If the change is intended, regenerate with GRAFT_UPDATE_GOLDEN=1.";
}

}  // namespace graft::test
