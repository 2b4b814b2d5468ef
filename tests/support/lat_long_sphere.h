// A generated closed mesh of the published dataset's face count, for tests and benchmarks alike
// (bench/ includes it from here; tests never include bench/ code).
#pragma once

#include <cmath>
#include <cstdint>

#include "texsal/mesh/textured_mesh.h"

namespace texsal::test {

/// A closed genus-0 latitude-longitude sphere with `segments` x (`rings` - 1) x 2 faces
/// (166 x 99 x 2 = 32,868, the published dataset's face count), wavy so curvature varies, with a
/// spherical UV map (seam along one meridian) and one material using a generated texture.
inline TexturedMesh lat_long_sphere(int segments = 166, int rings = 100, int texture_size = 1024) {
  TexturedMesh m;
  const double pi = std::acos(-1.0);
  auto radius = [&](double th, double ph) {
    return 1.0 + 0.05 * std::sin(5 * th) * std::cos(7 * ph);
  };
  m.positions.insert(m.positions.end(), {0.f, static_cast<float>(radius(0, 0)), 0.f});
  for (int r = 1; r < rings; ++r) {
    const double th = pi * r / rings;
    for (int s = 0; s < segments; ++s) {
      const double ph = 2 * pi * s / segments;
      const double rad = radius(th, ph);
      m.positions.insert(m.positions.end(),
                         {static_cast<float>(rad * std::sin(th) * std::cos(ph)),
                          static_cast<float>(rad * std::cos(th)),
                          static_cast<float>(rad * std::sin(th) * std::sin(ph))});
    }
  }
  const int south = static_cast<int>(m.positions.size() / 3);
  m.positions.insert(m.positions.end(), {0.f, static_cast<float>(-radius(pi, 0)), 0.f});
  // UVs: (segments + 1) x (rings + 1) grid, so the seam column is duplicated.
  for (int r = 0; r <= rings; ++r)
    for (int s = 0; s <= segments; ++s)
      m.uvs.insert(m.uvs.end(),
                   {static_cast<float>(s) / segments, 1.f - static_cast<float>(r) / rings});
  auto vid = [&](int r, int s) {
    return r == 0 ? 0 : r == rings ? south : 1 + (r - 1) * segments + s % segments;
  };
  auto tid = [&](int r, int s) { return r * (segments + 1) + s; };
  auto tri = [&](int r0, int s0, int r1, int s1, int r2, int s2) {
    m.faces.insert(m.faces.end(), {vid(r0, s0), vid(r1, s1), vid(r2, s2)});
    m.face_uvs.insert(m.face_uvs.end(), {tid(r0, s0), tid(r1, s1), tid(r2, s2)});
  };
  for (int r = 0; r < rings; ++r) {
    for (int s = 0; s < segments; ++s) {
      if (r == 0) {
        tri(0, s, 1, s + 1, 1, s);
      } else if (r == rings - 1) {
        tri(r, s, r, s + 1, rings, s);
      } else {
        tri(r, s, r, s + 1, r + 1, s + 1);
        tri(r, s, r + 1, s + 1, r + 1, s);
      }
    }
  }
  Image img;
  img.width = img.height = texture_size;
  img.channels = 3;
  img.pixels.resize(static_cast<size_t>(texture_size) * texture_size * 3);
  for (int y = 0; y < texture_size; ++y)
    for (int x = 0; x < texture_size; ++x) {
      uint8_t* p = img.pixels.data() + (static_cast<size_t>(y) * texture_size + x) * 3;
      p[0] = static_cast<uint8_t>((x * 7) ^ (y * 3));
      p[1] = static_cast<uint8_t>(((x / 32 + y / 32) % 2) * 200 + 20);
      p[2] = static_cast<uint8_t>(y / 4);
    }
  img.name = "generated.png";
  m.images.push_back(std::move(img));
  Material mat;
  mat.name = "generated";
  mat.base_color_image = 0;
  m.materials.push_back(mat);
  m.face_materials.assign(m.faces.size() / 3, 0);
  m.source_path = "lat_long_sphere";
  return m;
}

}  // namespace texsal::test
