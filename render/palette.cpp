#include "render/palette.hpp"

#include <cmath>

#include "core/util/error.hpp"

namespace graft::render {
namespace {

constexpr Rgb8 kPalette[] = {
    {128, 176, 216},  // sky blue
    {150, 202, 136},  // sage green
    {238, 204, 108},  // soft gold
    {184, 150, 210},  // lavender
    {232, 156, 124},  // salmon
    {112, 196, 192},  // teal
    {232, 140, 168},  // rose
    {200, 180, 150},  // sand
    {120, 130, 200},  // cornflower
    {190, 220, 100},  // lime
    {176, 228, 204},  // mint
    {150, 150, 170},  // slate
};

Rgb8 hsv(float h, float s, float v) {
  const float c = v * s;
  const float hp = std::fmod(h * 6.0f, 6.0f);
  const float x = c * (1.0f - std::fabs(std::fmod(hp, 2.0f) - 1.0f));
  float r = 0, g = 0, b = 0;
  if (hp < 1) { r = c; g = x; }
  else if (hp < 2) { r = x; g = c; }
  else if (hp < 3) { g = c; b = x; }
  else if (hp < 4) { g = x; b = c; }
  else if (hp < 5) { r = x; b = c; }
  else { r = c; b = x; }
  const float m = v - c;
  auto to8 = [&](float f) { return static_cast<std::uint8_t>(std::lround(255.0f * (f + m))); };
  return {to8(r), to8(g), to8(b)};
}

}  // namespace

Rgb8 label_color(int k) {
  if (k < 0) return kUnlabeledColor;
  constexpr int n = static_cast<int>(sizeof kPalette / sizeof kPalette[0]);
  if (k < n) return kPalette[k];
  const float golden = 0.6180339887f;
  const float hue = std::fmod(0.11f + golden * static_cast<float>(k), 1.0f);
  const float sat = (k % 2 == 0) ? 0.42f : 0.32f;
  return hsv(hue, sat, 0.88f);
}

Rgb8 parse_hex_color(const std::string& text) {
  std::string s = text;
  if (!s.empty() && s[0] == '#') s.erase(0, 1);
  if (s.size() != 6 || s.find_first_not_of("0123456789abcdefABCDEF") != std::string::npos) {
    throw InputError("not a color (expected #rrggbb): '" + text + "'");
  }
  const unsigned long value = std::stoul(s, nullptr, 16);
  return {static_cast<std::uint8_t>(value >> 16), static_cast<std::uint8_t>(value >> 8),
          static_cast<std::uint8_t>(value)};
}

}  // namespace graft::render
