#include "render/palette.hpp"

#include <cctype>
#include <cmath>
#include <cstdint>
#include <string>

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
  if (hp < 1) {
    r = c;
    g = x;
  } else if (hp < 2) {
    r = x;
    g = c;
  } else if (hp < 3) {
    g = c;
    b = x;
  } else if (hp < 4) {
    g = x;
    b = c;
  } else if (hp < 5) {
    r = x;
    b = c;
  } else {
    r = c;
    b = x;
  }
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

namespace {

// Why a table and not only a hash: the 12 hand-picked colors are the distinct ones, and a hash
// of 5 to 11 names into 12 colors gives two labels of a category the same color most of the time
// (the birthday problem). So the names Graft meets (the labels of the PSB categories and of the
// generated creatures, synth::family_labels) have fixed entries, chosen so that the labels of
// each category are all different; names that play the same part in different categories share
// one (torso and body; upperleg and leg; upperarm, wing and fin; ear, earhorn and antenna; tail
// and stabilizer). The generated biped's labels keep the entries their file order gave them.
struct NamedColor {
  const char* name;  // lower case (label_key)
  int entry;         // into kPalette
};
constexpr NamedColor kNamedColors[] = {
    {"head", 0},    {"torso", 1},    {"body", 1},    {"upperarm", 2}, {"wing", 2},    {"fin", 2},   {"lowerarm", 3},
    {"hand", 4},    {"upperleg", 5}, {"leg", 5},     {"lowerleg", 6}, {"neck", 6},    {"foot", 7},  {"thumb", 7},
    {"back", 8},    {"rudder", 8},   {"ear", 9},     {"earhorn", 9},  {"antenna", 9}, {"tail", 10}, {"stabilizer", 10},
    {"finger1", 2}, {"finger2", 3},  {"finger3", 5}, {"finger4", 6},
};

// FNV-1a: stable across runs, platforms and compilers (std::hash is not).
std::uint32_t fnv1a(const std::string& s) {
  std::uint32_t h = 2166136261u;
  for (unsigned char c : s) {
    h ^= c;
    h *= 16777619u;
  }
  return h;
}

}  // namespace

Rgb8 label_color(const std::string& name) {
  std::string key = name;
  for (char& c : key) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  for (const NamedColor& n : kNamedColors) {
    if (key == n.name) return kPalette[n.entry];
  }
  // Another name: one of 1024 golden-angle hues past the hand-picked ones. Two such names can
  // meet on one color (about 1 in 1024 a pair), and a hue can come near a hand-picked color.
  constexpr int n = static_cast<int>(sizeof kPalette / sizeof kPalette[0]);
  return label_color(n + static_cast<int>(fnv1a(key) % 1024u));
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
