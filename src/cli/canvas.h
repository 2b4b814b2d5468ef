// A small RGB raster canvas with a 3x5 pixel font, for the PNG plots of the CLI (training curves,
// analyze's bars). Upper-case letters, digits and a few signs; lower case is drawn upper case.
#pragma once

#include <algorithm>
#include <array>
#include <cctype>
#include <cstdint>
#include <string>
#include <vector>

#include "texsal/mesh/image.h"

namespace texsal::cli {

using Rgb = std::array<uint8_t, 3>;

// clang-format off
inline const char* glyph(char c) {
  switch (std::toupper(static_cast<unsigned char>(c))) {
    case '0': return "111101101101111";
    case '1': return "010110010010111";
    case '2': return "111001111100111";
    case '3': return "111001111001111";
    case '4': return "101101111001001";
    case '5': return "111100111001111";
    case '6': return "111100111101111";
    case '7': return "111001001001001";
    case '8': return "111101111101111";
    case '9': return "111101111001111";
    case '.': return "000000000000010";
    case '%': return "101001010100101";
    case '-': return "000000111000000";
    case '+': return "000010111010000";
    case ':': return "000010000010000";
    case '/': return "001001010100100";
    case '(': return "010100100100010";
    case ')': return "010001001001010";
    case 'A': return "010101111101101";
    case 'B': return "110101110101110";
    case 'C': return "011100100100011";
    case 'D': return "110101101101110";
    case 'E': return "111100110100111";
    case 'F': return "111100110100100";
    case 'G': return "011100101101011";
    case 'H': return "101101111101101";
    case 'I': return "111010010010111";
    case 'J': return "001001001101010";
    case 'K': return "101101110101101";
    case 'L': return "100100100100111";
    case 'M': return "101111111101101";
    case 'N': return "110101101101101";
    case 'O': return "010101101101010";
    case 'P': return "111101111100100";
    case 'Q': return "010101101110011";
    case 'R': return "110101110101101";
    case 'S': return "011100010001110";
    case 'T': return "111010010010010";
    case 'U': return "101101101101111";
    case 'V': return "101101101101010";
    case 'W': return "101101111111101";
    case 'X': return "101101010101101";
    case 'Y': return "101101010010010";
    case 'Z': return "111001010100111";
    default: return "000000000000000";
  }
}
// clang-format on

/// Draws `s` in the 3x5 font at (x, y), each font pixel a scale x scale block, by calling
/// set(x, y) for every pixel it covers; 4 x scale pixels per character.
template <typename SetPixel>
void draw_text(int x, int y, const std::string& s, int scale, SetPixel&& set) {
  for (char ch : s) {
    const char* g = glyph(ch);
    for (int r = 0; r < 5; ++r)
      for (int k = 0; k < 3; ++k)
        if (g[r * 3 + k] == '1')
          for (int yy = 0; yy < scale; ++yy)
            for (int xx = 0; xx < scale; ++xx) set(x + k * scale + xx, y + r * scale + yy);
    x += 4 * scale;
  }
}

struct Canvas {
  int w, h;
  std::vector<uint8_t> px;
  Canvas(int width, int height)
      : w(width), h(height), px(static_cast<size_t>(width) * height * 3, 255) {}
  void set(int x, int y, Rgb c) {
    if (x < 0 || y < 0 || x >= w || y >= h) return;
    uint8_t* p = &px[(static_cast<size_t>(y) * w + x) * 3];
    p[0] = c[0];
    p[1] = c[1];
    p[2] = c[2];
  }
  void rect(int x0, int y0, int x1, int y1, Rgb c) {
    for (int y = std::min(y0, y1); y <= std::max(y0, y1); ++y)
      for (int x = std::min(x0, x1); x <= std::max(x0, x1); ++x) set(x, y, c);
  }
  /// A line `thick` pixels wide (Bresenham with square pen).
  void line(int x0, int y0, int x1, int y1, Rgb c, int thick = 2) {
    const int dx = std::abs(x1 - x0), dy = -std::abs(y1 - y0);
    const int sx = x0 < x1 ? 1 : -1, sy = y0 < y1 ? 1 : -1;
    int err = dx + dy;
    for (;;) {
      rect(x0 - thick / 2, y0 - thick / 2, x0 + (thick - 1) / 2, y0 + (thick - 1) / 2, c);
      if (x0 == x1 && y0 == y1) break;
      const int e2 = 2 * err;
      if (e2 >= dy) {
        err += dy;
        x0 += sx;
      }
      if (e2 <= dx) {
        err += dx;
        y0 += sy;
      }
    }
  }
  void text(int x, int y, const std::string& s, int scale, Rgb c) {
    draw_text(x, y, s, scale, [&](int gx, int gy) { set(gx, gy, c); });
  }
  /// The canvas as PNG bytes (it is left empty).
  std::vector<uint8_t> encode_png() {
    Image img;
    img.width = w;
    img.height = h;
    img.channels = 3;
    img.pixels = std::move(px);
    return texsal::encode_png(img);
  }
  static int text_width(const std::string& s, int scale) {
    return static_cast<int>(s.size()) * 4 * scale;
  }
};

}  // namespace texsal::cli
