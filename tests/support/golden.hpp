#pragma once
// Golden-image comparison for screenshot tests.
//
// A pixel of one picture matches if some pixel within `shift` pixels of the same place in the
// other picture is within `channel_tolerance` on every channel; the comparison runs both ways.
// So a one-pixel shift of the whole picture (or rasterization jitter along edges) passes, while
// a missing or moved feature of more than `max_bad_fraction` of the picture fails.
//
// Regenerating: run the test with GRAFT_UPDATE_GOLDEN=1 (e.g.
//   GRAFT_UPDATE_GOLDEN=1 build/graft_tests --gtest_filter='Golden*'
// ), look at the new files under assets/golden/, and commit them.
#include <filesystem>
#include <string>

#include "render/image.hpp"

namespace graft::test {

struct ImageDiff {
  bool same_size = false;
  long bad_pixels = 0;  // pixels without a match, counted over both directions
  long total_pixels = 0;
  int max_difference = 0;  // largest unmatched channel difference
  double bad_fraction() const { return total_pixels ? double(bad_pixels) / double(total_pixels) : 1.0; }
};

struct CompareOptions {
  int shift = 1;                    // neighborhood radius in pixels (default 1)
  int channel_tolerance = 24;       // per channel, 0..255 (default 24)
  double max_bad_fraction = 0.002;  // default 0.2% of the pixels
};

ImageDiff compare_images(const render::Image& a, const render::Image& b, const CompareOptions& options = {});
bool images_match(const render::Image& a, const render::Image& b, const CompareOptions& options = {});

// The source tree's assets/golden/<name>.png.
std::filesystem::path golden_path(const std::string& name);

// Compares `actual` with the golden image `name`; with GRAFT_UPDATE_GOLDEN=1 writes it instead.
// On a mismatch writes the actual picture beside the temporary directory and returns a message;
// returns an empty string when it matches.
std::string check_golden(const render::Image& actual, const std::string& name, const CompareOptions& options = {});

}  // namespace graft::test
