// The figure of texsal render, shared by the commands that draw one (render, gaze, train): one row
// per map, each with its label strip, `views` turntable columns and a colour bar with the range;
// fixation dots on the surface. Header-only like canvas.h.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <string>
#include <utility>
#include <vector>

#include "cli/canvas.h"
#include "texsal/mesh/image.h"
#include "texsal/render/renderer.h"
#include "texsal/render/viewer.h"
#include "texsal/texture/heatmap.h"

namespace texsal::cli {

// An RGBA figure, written into with the 3x5 font of canvas.h (draw_text).
struct Figure {
  Image img;
  Figure(int w, int h, std::array<uint8_t, 3> bg, bool transparent) {
    img.width = w;
    img.height = h;
    img.channels = 4;
    img.pixels.resize(static_cast<size_t>(w) * h * 4);
    for (size_t i = 0; i < img.pixels.size(); i += 4) {
      img.pixels[i] = bg[0];
      img.pixels[i + 1] = bg[1];
      img.pixels[i + 2] = bg[2];
      img.pixels[i + 3] = transparent ? 0 : 255;
    }
  }
  void set(int x, int y, Rgb c) {
    if (x < 0 || y < 0 || x >= img.width || y >= img.height) return;
    uint8_t* p = &img.pixels[(static_cast<size_t>(y) * img.width + x) * 4];
    p[0] = c[0];
    p[1] = c[1];
    p[2] = c[2];
    p[3] = 255;
  }
  void paste(const Image& panel, int x0, int y0) {
    for (int y = 0; y < panel.height; ++y)
      for (int x = 0; x < panel.width; ++x) {
        const uint8_t* s = panel.pixel(x, y);
        uint8_t* d = &img.pixels[(static_cast<size_t>(y0 + y) * img.width + x0 + x) * 4];
        std::copy(s, s + 4, d);
      }
  }
  void text(int x, int y, const std::string& s, int scale, Rgb c) {
    draw_text(x, y, s, scale, [&](int gx, int gy) { set(gx, gy, c); });
  }
};

// A fixation dot: a dark disc in a white ring, edges anti-aliased by the covered share of each
// pixel (4x4 sub-samples), painted into an RGBA view.
inline void draw_dot(Image& img, double cx, double cy, double radius) {
  const double ring = radius + std::max(1.0, radius * 0.25);
  const int x0 = std::max(0, static_cast<int>(cx - ring - 1));
  const int x1 = std::min(img.width - 1, static_cast<int>(cx + ring + 1));
  const int y0 = std::max(0, static_cast<int>(cy - ring - 1));
  const int y1 = std::min(img.height - 1, static_cast<int>(cy + ring + 1));
  for (int y = y0; y <= y1; ++y)
    for (int x = x0; x <= x1; ++x) {
      int in_disc = 0, in_ring = 0;
      for (int sy = 0; sy < 4; ++sy)
        for (int sx = 0; sx < 4; ++sx) {
          const double d = std::hypot(x + (sx + 0.5) / 4 - cx, y + (sy + 0.5) / 4 - cy);
          in_disc += d <= radius;
          in_ring += d > radius && d <= ring;
        }
      if (in_disc + in_ring == 0) continue;
      uint8_t* p = &img.pixels[(static_cast<size_t>(y) * img.width + x) * 4];
      for (int k = 0; k < 3; ++k) {
        const double mixed =
            (p[k] * (16 - in_disc - in_ring) + 20.0 * in_disc + 255.0 * in_ring) / 16;
        p[k] = static_cast<uint8_t>(std::lround(mixed));
      }
      p[3] = static_cast<uint8_t>(std::max<int>(p[3], (255 * (in_disc + in_ring) + 8) / 16));
    }
}

struct FigureRow {
  std::string label;                           ///< empty: no label strip
  const std::vector<float>* values = nullptr;  ///< per face; null: the textured mesh
};

struct FigureOptions {
  render::RenderOptions render;  ///< each view's size and shading (mode kTextured: no maps)
  render::OrbitOptions orbit;    ///< the first view; the others step the azimuth by 360/views
  int views = 1;
  HeatmapOptions range;  ///< colour range rule of every row
  /// Fixations, drawn as dots sized by duration (as read by read_fixations_csv).
  std::vector<render::ViewerOptions::Fixation> fixations;
};

inline std::string figure_number(float v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.3g", static_cast<double>(v));
  return buf;
}

/// The figure: rows x views panels of `renderer`'s mesh. Labels are drawn when any row has one.
inline Image compose_figure(const render::Renderer& renderer, const std::vector<FigureRow>& rows,
                            const FigureOptions& fo) {
  const render::RenderOptions& ro = fo.render;
  const int n = std::max<int>(1, static_cast<int>(rows.size()));
  const bool heat = ro.mode != render::Shading::kTextured;
  const bool labels =
      std::any_of(rows.begin(), rows.end(), [](const FigureRow& r) { return !r.label.empty(); });
  const int scale = std::max(2, ro.height / 200);
  const int label_h = labels ? 9 * scale : 0, bar_h = heat ? 14 * scale : 0;
  const int row_h = label_h + ro.height + bar_h;
  Figure fig(fo.views * ro.width, n * row_h, ro.background, ro.transparent);
  const Rgb ink = {30, 30, 30};
  float longest = 0.f;
  std::vector<std::pair<int32_t, std::array<float, 3>>> dots;
  for (const render::ViewerOptions::Fixation& f : fo.fixations) {
    longest = std::max(longest, f.duration_s);
    dots.push_back({f.face, f.barycentric});
  }
  for (int r = 0; r < n; ++r) {
    const std::vector<float>* values = rows.empty() ? nullptr : rows[r].values;
    render::RenderOptions o = ro;
    if (values != nullptr) {
      std::vector<float> unused;
      const auto lohi = normalize_values(*values, fo.range, &unused);
      o.lo = lohi[0];
      o.hi = lohi[1];
    }
    const int y0 = r * row_h;
    if (labels && !rows.empty()) fig.text(2 * scale, y0 + 2 * scale, rows[r].label, scale, ink);
    render::Frame last;
    for (int v = 0; v < fo.views; ++v) {
      render::OrbitOptions orbit = fo.orbit;
      orbit.azimuth = fo.orbit.azimuth + 360.0 * v / fo.views;
      const render::Camera cam =
          render::orbit_camera(renderer.sphere(), orbit, static_cast<double>(ro.width) / ro.height);
      last = renderer.render(cam, o, values);
      if (!dots.empty()) {
        // Radius from 0.3 % to 1.1 % of the view's height, growing with the square root of the
        // duration (the dot's area with the duration); hidden fixations are left out.
        const auto at = renderer.project(cam, ro.width, ro.height, dots);
        for (size_t i = 0; i < dots.size(); ++i) {
          if (!at[i].visible) continue;
          const double share = longest > 0 ? std::sqrt(fo.fixations[i].duration_s / longest) : 1.0;
          draw_dot(last.image, at[i].x, at[i].y, ro.height * (0.003 + 0.008 * share));
        }
      }
      fig.paste(last.image, v * ro.width, y0 + label_h);
    }
    if (heat) {
      // The colour bar under the row, with its range at the ends.
      const int by = y0 + label_h + ro.height + 2 * scale, bw = std::min(ro.width / 2, 400);
      const int bx = (fig.img.width - bw) / 2;
      for (int x = 0; x < bw; ++x) {
        const auto c = colormap_rgb(o.colormap, static_cast<float>(x) / (bw - 1));
        for (int y = 0; y < 4 * scale; ++y) fig.set(bx + x, by + y, {c[0], c[1], c[2]});
      }
      const std::string lo = figure_number(last.lo), hi = figure_number(last.hi);
      fig.text(bx - Canvas::text_width(lo, scale) - 2 * scale, by, lo, scale, ink);
      fig.text(bx + bw + 2 * scale, by, hi, scale, ink);
    }
  }
  return std::move(fig.img);
}

/// RGBA images one above the other, left-aligned, on `background` (opaque).
inline Image stack_vertically(const std::vector<Image>& parts, std::array<uint8_t, 3> background) {
  int w = 0, h = 0;
  for (const Image& p : parts) {
    w = std::max(w, p.width);
    h += p.height;
  }
  Figure fig(w, h, background, false);
  int y = 0;
  for (const Image& p : parts) {
    fig.paste(p, 0, y);
    y += p.height;
  }
  return std::move(fig.img);
}

}  // namespace texsal::cli
