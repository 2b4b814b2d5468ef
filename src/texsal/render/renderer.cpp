#include "texsal/render/renderer.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <string>

#include "texsal/mesh/error.h"
#include "texsal/mesh/weld.h"
#include "texsal/raycast/scene.h"
#include "texsal/texture/sampling.h"
#include "texsal/util/parallel.h"

namespace texsal::render {

struct Renderer::Impl {
  const TexturedMesh& mesh;
  RaycastDevice device;
  RaycastScene scene;
  WeldResult weld;
  std::vector<Eigen::Vector3f> face_normal;    // unit, counter-clockwise
  std::vector<Eigen::Vector3f> vertex_normal;  // per welded vertex, area-weighted, unit
  std::vector<float> face_area;

  explicit Impl(const TexturedMesh& m)
      : mesh(m), device("threads=2"), scene(device, m), weld(weld_positions(m)) {
    const int32_t nf = m.num_faces();
    face_normal.resize(nf);
    vertex_normal.assign(weld.num_welded, Eigen::Vector3f::Zero());
    face_area.resize(nf);
    for (int32_t f = 0; f < nf; ++f) {
      const Eigen::Vector3f a = scene.corner(f, 0), b = scene.corner(f, 1), c = scene.corner(f, 2);
      const Eigen::Vector3f n = (b - a).cross(c - a);  // |n| = twice the area
      const float len = n.norm();
      face_normal[f] = len > 0 ? Eigen::Vector3f(n / len) : Eigen::Vector3f::Zero();
      face_area[f] = len / 2;
      for (int k = 0; k < 3; ++k) {
        const int32_t v = weld.faces[3 * f + k];
        vertex_normal[v] += n;
      }
    }
    for (Eigen::Vector3f& n : vertex_normal) {
      const float len = n.norm();
      if (len > 0) n /= len;
    }
  }

  // Shading normal at a hit, facing the viewer: the interpolated vertex normal where it stays
  // within 60 degrees of the face's (so hard edges stay hard), else the face normal.
  Eigen::Vector3f normal_at(const Hit& h, const Eigen::Vector3f& dir) const {
    const Eigen::Vector3f& fn = face_normal[h.face];
    const int32_t* w = &weld.faces[3 * static_cast<size_t>(h.face)];
    Eigen::Vector3f n = (1 - h.u - h.v) * vertex_normal[w[0]] + h.u * vertex_normal[w[1]] +
                        h.v * vertex_normal[w[2]];
    const float len = n.norm();
    n = len > 0 && n.dot(fn) > 0.5f * len ? Eigen::Vector3f(n / len) : fn;
    return n.dot(dir) > 0 ? Eigen::Vector3f(-n) : n;
  }
};

Renderer::Renderer(const TexturedMesh& mesh) {
  if (mesh.num_faces() < 1) throw InvalidInputError(mesh.source_path + ": the mesh has no faces");
  impl_ = std::make_unique<Impl>(mesh);
  sphere_ = bounding_sphere(mesh);
}

Renderer::~Renderer() = default;

bool Renderer::has_uvs() const {
  return impl_->mesh.has_uvs();
}

std::vector<Renderer::ScreenPoint> Renderer::project(
    const Camera& camera, int width, int height,
    const std::vector<std::pair<int32_t, std::array<float, 3>>>& surface_points) const {
  std::vector<ScreenPoint> out;
  out.reserve(surface_points.size());
  for (const auto& [face, b] : surface_points) {
    ScreenPoint s;
    if (face < 0 || face >= impl_->mesh.num_faces())
      throw InvalidInputError("a surface point lies on face " + std::to_string(face) +
                              " but the mesh has " + std::to_string(impl_->mesh.num_faces()) +
                              " faces");
    Eigen::Vector3d p = Eigen::Vector3d::Zero();
    for (int k = 0; k < 3; ++k) p += b[k] * impl_->scene.corner(face, k).cast<double>();
    if (camera.project(p, width, height, &s.x, &s.y)) {
      const Eigen::Vector3d d = p - camera.eye;
      Ray ray;
      ray.origin = camera.eye.cast<float>();
      ray.dir = d.normalized().cast<float>();
      const Hit hit = impl_->scene.intersect(ray);
      s.visible = hit.face == kNone || hit.t >= d.norm() - 2e-3 * sphere_.radius;
    }
    out.push_back(s);
  }
  return out;
}

namespace {

struct Sample {
  bool hit = false;
  int32_t face = kNone;
  Eigen::Vector3f rgb = Eigen::Vector3f::Zero();  // [0,1]
};

}  // namespace

Frame Renderer::render(const Camera& camera, const RenderOptions& o,
                       const std::vector<float>* face_values) const {
  const Impl& m = *impl_;
  const int32_t nf = m.mesh.num_faces();
  if (o.width < 1 || o.height < 1 || o.width > 16384 || o.height > 16384)
    throw InvalidInputError("--size " + std::to_string(o.width) + "x" + std::to_string(o.height) +
                            ": width and height must lie between 1 and 16384");
  const bool heat = o.mode != Shading::kTextured;
  if (heat && face_values == nullptr)
    throw InvalidInputError("a heat-map picture needs per-face values (--values)");
  if (face_values != nullptr && static_cast<int32_t>(face_values->size()) != nf)
    throw InvalidInputError("the values hold " + std::to_string(face_values->size()) +
                            " entries for a mesh of " + std::to_string(nf) +
                            " faces; give one value per face in the file's face order");
  Frame frame;
  frame.lo = o.lo;
  frame.hi = o.hi;
  if (face_values != nullptr && !(o.lo < o.hi)) {
    frame.lo = *std::min_element(face_values->begin(), face_values->end());
    frame.hi = *std::max_element(face_values->begin(), face_values->end());
  }
  if (!(frame.lo < frame.hi)) frame.hi = frame.lo + 1.f;

  // Per welded vertex: the area-weighted mean of its faces' values (smooth heat).
  std::vector<float> vertex_value;
  if (heat && o.smooth_heat) {
    std::vector<double> sum(m.weld.num_welded, 0.0), area(m.weld.num_welded, 0.0);
    for (int32_t f = 0; f < nf; ++f) {
      const double a = m.face_area[f] + 1e-30;
      for (int k = 0; k < 3; ++k) {
        const int32_t v = m.weld.faces[3 * f + k];
        sum[v] += a * (*face_values)[f];
        area[v] += a;
      }
    }
    vertex_value.resize(m.weld.num_welded);
    for (int32_t v = 0; v < m.weld.num_welded; ++v)
      vertex_value[v] = area[v] > 0 ? static_cast<float>(sum[v] / area[v]) : 0.f;
  }

  const Eigen::Vector3f forward = camera.forward().cast<float>();
  const Eigen::Vector3f right = forward.cross(camera.up.cast<float>()).normalized();
  const Eigen::Vector3f up = right.cross(forward);
  // A key light from the upper left, in front of the mesh.
  const Eigen::Vector3f key = (-0.45f * right + 0.65f * up - 0.6f * forward).normalized();
  const float span = frame.hi - frame.lo;

  auto shade = [&](const Ray& ray) {
    Sample s;
    const Hit h = m.scene.intersect(ray);
    if (h.face == kNone) return s;
    s.hit = true;
    s.face = h.face;
    const Eigen::Vector3f n = m.normal_at(h, ray.dir);
    const float light =
        0.28f + 0.52f * std::max(0.f, n.dot(key)) + 0.32f * std::max(0.f, -n.dot(ray.dir));
    Eigen::Vector3f base(0.78f, 0.78f, 0.78f);
    if (o.mode != Shading::kHeat) {
      const Material* mat = m.mesh.face_material(h.face);
      if (mat != nullptr) base = sample_material(m.mesh, *mat, h.uv, Filter::kBilinear).head<3>();
    }
    if (heat) {
      float v;
      if (o.smooth_heat) {
        const int32_t* w = &m.weld.faces[3 * static_cast<size_t>(h.face)];
        v = (1 - h.u - h.v) * vertex_value[w[0]] + h.u * vertex_value[w[1]] +
            h.v * vertex_value[w[2]];
      } else {
        v = (*face_values)[h.face];
      }
      const std::array<uint8_t, 3> c = colormap_rgb(o.colormap, (v - frame.lo) / span);
      const Eigen::Vector3f hc(c[0] / 255.f, c[1] / 255.f, c[2] / 255.f);
      const float w = o.mode == Shading::kHeat ? 1.f : std::clamp(o.blend, 0.f, 1.f);
      base = w * hc + (1 - w) * base;
    }
    // The heat map is shaded more gently than the texture so its colours stay readable.
    const float l = o.mode == Shading::kTextured ? light : 0.45f + 0.55f * light;
    s.rgb = (base * std::min(l, 1.15f)).cwiseMin(1.f);
    return s;
  };

  const int w = o.width, hgt = o.height, ss = std::max(1, o.samples);
  std::vector<Sample> centre(static_cast<size_t>(w) * hgt);
  const int threads = resolve_threads(o.threads);
  parallel_chunks(hgt, threads, 8, [&](int64_t y0, int64_t y1, int) {
    for (int64_t y = y0; y < y1; ++y)
      for (int x = 0; x < w; ++x) centre[y * w + x] = shade(camera.ray(x + 0.5, y + 0.5, w, hgt));
  });

  Image& img = frame.image;
  img.width = w;
  img.height = hgt;
  img.channels = 4;
  img.name = "render.png";
  img.pixels.assign(static_cast<size_t>(w) * hgt * 4, 0);
  const Eigen::Vector3f bg(o.background[0] / 255.f, o.background[1] / 255.f,
                           o.background[2] / 255.f);
  std::vector<int64_t> covered(threads, 0);
  parallel_chunks(hgt, threads, 8, [&](int64_t y0, int64_t y1, int t) {
    int64_t chunk_covered = 0;  // summed here, not in covered[t]: neighbours share a cache line
    for (int64_t y = y0; y < y1; ++y)
      for (int x = 0; x < w; ++x) {
        const Sample& c = centre[y * w + x];
        // A pixel whose centre sample differs from a 4-neighbour's in hit, or in face normal by
        // more than 25 degrees, lies on a silhouette or a crease: it gets ss x ss samples.
        bool edge = false;
        const int nx[4] = {x - 1, x + 1, x, x},
                  ny[4] = {static_cast<int>(y), static_cast<int>(y), static_cast<int>(y) - 1,
                           static_cast<int>(y) + 1};
        for (int k = 0; k < 4 && !edge; ++k)
          if (nx[k] >= 0 && nx[k] < w && ny[k] >= 0 && ny[k] < hgt) {
            const Sample& nb = centre[static_cast<size_t>(ny[k]) * w + nx[k]];
            edge = nb.hit != c.hit ||
                   (c.hit && m.face_normal[nb.face].dot(m.face_normal[c.face]) < 0.9f);
          }
        Eigen::Vector3f sum = Eigen::Vector3f::Zero();
        int hits = 0, n = 1;
        if (edge && ss > 1) {
          n = ss * ss;
          for (int j = 0; j < ss; ++j)
            for (int i = 0; i < ss; ++i) {
              const Sample s = shade(camera.ray(x + (i + 0.5) / ss, y + (j + 0.5) / ss, w, hgt));
              if (s.hit) {
                sum += s.rgb;
                ++hits;
              }
            }
        } else if (c.hit) {
          sum = c.rgb;
          hits = 1;
        }
        if (hits > 0) ++chunk_covered;
        const float cover = static_cast<float>(hits) / n;
        Eigen::Vector3f rgb;
        uint8_t alpha = 255;
        if (o.transparent) {
          rgb = hits > 0 ? Eigen::Vector3f(sum / hits) : Eigen::Vector3f::Zero();
          alpha = static_cast<uint8_t>(std::lround(255 * cover));
        } else {
          rgb = (sum + (n - hits) * bg) / n;
        }
        uint8_t* p = &img.pixels[(static_cast<size_t>(y) * w + x) * 4];
        for (int k = 0; k < 3; ++k)
          p[k] = static_cast<uint8_t>(std::lround(255 * std::clamp(rgb[k], 0.f, 1.f)));
        p[3] = alpha;
      }
    covered[t] += chunk_covered;
  });
  for (int64_t c : covered) frame.covered_pixels += c;
  return frame;
}

}  // namespace texsal::render
