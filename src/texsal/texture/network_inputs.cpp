#include "texsal/texture/network_inputs.h"

#include <algorithm>
#include <cmath>

#include "texsal/mesh/atomic_file.h"
#include "texsal/mesh/error.h"
#include "texsal/mesh/geometry.h"
#include "texsal/mesh/npy.h"
#include "texsal/texture/grid_sample.h"
#include "texsal/texture/uv_grid.h"

namespace texsal {

namespace {

int32_t dominant_textured_material(const TexturedMesh& mesh) {
  std::vector<int64_t> count(mesh.materials.size(), 0);
  for (int32_t m : mesh.face_materials)
    if (m != kNone) ++count[m];
  int32_t best = kNone;
  for (int32_t m = 0; m < static_cast<int32_t>(mesh.materials.size()); ++m) {
    if (mesh.materials[m].base_color_image == kNone) continue;
    if (best == kNone || count[m] > count[best]) best = m;
  }
  return best;
}

// torchvision Resize on a tensor (bilinear, align_corners=False, no antialias) of one channel
// plane.
void resize_bilinear(const float* src, int64_t sh, int64_t sw, float* dst, int64_t dh, int64_t dw) {
  const double scale_y = static_cast<double>(sh) / dh, scale_x = static_cast<double>(sw) / dw;
  std::vector<int64_t> x0(dw), x1(dw);
  std::vector<float> ax(dw);
  for (int64_t x = 0; x < dw; ++x) {
    const double s = std::max(0.0, (x + 0.5) * scale_x - 0.5);
    x0[x] = std::min<int64_t>(static_cast<int64_t>(s), sw - 1);
    x1[x] = std::min<int64_t>(x0[x] + 1, sw - 1);
    ax[x] = static_cast<float>(s - x0[x]);
  }
  for (int64_t y = 0; y < dh; ++y) {
    const double s = std::max(0.0, (y + 0.5) * scale_y - 0.5);
    const int64_t y0 = std::min<int64_t>(static_cast<int64_t>(s), sh - 1);
    const int64_t y1 = std::min<int64_t>(y0 + 1, sh - 1);
    const float ay = static_cast<float>(s - y0);
    const float* r0 = src + y0 * sw;
    const float* r1 = src + y1 * sw;
    float* out = dst + y * dw;
    for (int64_t x = 0; x < dw; ++x) {
      const float top = r0[x0[x]] + ax[x] * (r0[x1[x]] - r0[x0[x]]);
      const float bottom = r1[x0[x]] + ax[x] * (r1[x1[x]] - r1[x0[x]]);
      out[x] = top + ay * (bottom - top);
    }
  }
}

}  // namespace

NetworkInputs prepare_network_inputs(const TexturedMesh& mesh, const Topology& topology,
                                     const NetworkInputOptions& options) {
  const int32_t nf = mesh.num_faces();
  if (topology.num_faces() != nf) {
    throw Error("prepare_network_inputs: topology was built for another mesh");
  }
  NetworkInputs in;
  in.num_faces = nf;

  const FaceGeometry raw = compute_face_geometry(mesh.positions, mesh.faces);
  if (options.reject_degenerate) {
    const auto [lo, hi] = bounding_box(mesh);
    const double diag = (hi - lo).norm();
    for (int32_t f = 0; f < nf; ++f) {
      if (static_cast<double>(raw.areas[f]) <= 1e-14 * diag * diag) {
        throw InvalidInputError(mesh.source_path + ": face " + std::to_string(f) +
                                " has zero area, so its normal is undefined (" +
                                std::to_string(count_degenerate_faces(mesh)) +
                                " such faces); remove degenerate faces, or allow them "
                                "(--allow-degenerate) to get zero normals as the published code");
      }
    }
  }
  const Normalization norm = network_normalization(mesh.positions);
  const std::vector<float> p = apply_normalization(mesh.positions, norm);
  FaceGeometry g = compute_face_geometry(p, mesh.faces);
  in.areas = std::move(g.areas);
  in.positions = p;
  in.centers = std::move(g.centers);
  in.corners = std::move(g.corners);
  // Normals of the raw positions (the published code takes them before normalising).
  in.normals = raw.normals;

  in.neighbors.assign(topology.edge_neighbors.begin(), topology.edge_neighbors.end());
  const Rings rings = compute_rings(topology);
  in.ring_1.assign(rings.ring1.begin(), rings.ring1.end());
  in.ring_2.assign(rings.ring2.begin(), rings.ring2.end());
  in.ring_3.assign(rings.ring3.begin(), rings.ring3.end());
  in.uv_grid = compute_uv_grids(mesh, options.grid_expand);
  in.boundary_edges = topology.num_boundary_edges;
  in.nonmanifold_edges = topology.num_nonmanifold_edges;
  for (const Material& m : mesh.materials) in.textured_materials += m.base_color_image != kNone;

  // Texture: [3,H,W] floats in [0,1], shorter side resized, rows flipped (row 0 = v = 0).
  in.texture_material = dominant_textured_material(mesh);
  const int64_t size = options.texture_size;
  std::vector<float> planes;
  int64_t h = size, w = size;
  if (in.texture_material == kNone) {
    planes.assign(static_cast<size_t>(3 * h * w), 1.f);
  } else {
    const Image& img = mesh.images[mesh.materials[in.texture_material].base_color_image];
    const int64_t ih = img.height, iw = img.width;
    std::vector<float> src(static_cast<size_t>(3 * ih * iw));
    for (int64_t y = 0; y < ih; ++y) {
      for (int64_t x = 0; x < iw; ++x) {
        const uint8_t* px = img.pixel(static_cast<int>(x), static_cast<int>(y));
        for (int c = 0; c < 3; ++c) {
          const uint8_t v = img.channels >= 3 ? px[c] : px[0];
          src[static_cast<size_t>((c * ih + y) * iw + x)] = static_cast<float>(v) / 255.f;
        }
      }
    }
    if (std::min(ih, iw) == size) {
      h = ih;
      w = iw;
      planes = std::move(src);
    } else {
      // torchvision: the shorter side becomes `size`, the longer int(size * long / short).
      if (ih <= iw) {
        h = size;
        w = static_cast<int64_t>(static_cast<double>(size) * iw / ih);
      } else {
        w = size;
        h = static_cast<int64_t>(static_cast<double>(size) * ih / iw);
      }
      planes.resize(static_cast<size_t>(3 * h * w));
      for (int c = 0; c < 3; ++c) {
        resize_bilinear(src.data() + c * ih * iw, ih, iw, planes.data() + c * h * w, h, w);
      }
    }
  }
  in.texture_height = h;
  in.texture_width = w;
  in.texture.resize(planes.size());
  for (int c = 0; c < 3; ++c) {
    for (int64_t y = 0; y < h; ++y) {
      const float* row = planes.data() + (c * h + (h - 1 - y)) * w;
      float* out = in.texture.data() + (c * h + y) * w;
      if (options.imagenet_normalize) {
        for (int64_t x = 0; x < w; ++x) out[x] = (row[x] - kImageNetMean[c]) / kImageNetStd[c];
      } else {
        std::copy(row, row + w, out);
      }
    }
  }
  // Per-face colour: the texture at the face's UV centroid, with grid_sample's convention
  // (bilinear, align_corners, zero padding) on the flipped texture, so x = u (W-1), y = v (H-1).
  in.colors.assign(static_cast<size_t>(nf) * 3, 0.f);
  for (int32_t f = 0; f < nf; ++f) {
    Eigen::Vector2f uv = Eigen::Vector2f::Zero();
    for (int c = 0; c < 3; ++c) uv += mesh.corner_uv(f, c);
    uv /= 3.f;
    const SampleTaps t =
        bilinear_taps(uv.x() * static_cast<float>(w - 1), uv.y() * static_cast<float>(h - 1), w, h);
    for (int q = 0; q < 4; ++q) {
      if (t.weight[q] == 0.f) continue;
      for (int c = 0; c < 3; ++c) {
        in.colors[static_cast<size_t>(f) * 3 + c] +=
            t.weight[q] * in.texture[static_cast<size_t>(c * h * w + t.index[q])];
      }
    }
  }
  return in;
}

void write_network_inputs(const NetworkInputs& in, const std::string& dir) {
  ensure_directory(dir);
  const int64_t f = in.num_faces;
  write_npy(dir + "/centers.npy", in.centers, {f, 3});
  write_npy(dir + "/normals.npy", in.normals, {f, 3});
  write_npy(dir + "/corners.npy", in.corners, {f, 9});
  write_npy(dir + "/neighbors.npy", in.neighbors, {f, 3});
  write_npy(dir + "/ring_1.npy", in.ring_1, {f, 3});
  write_npy(dir + "/ring_2.npy", in.ring_2, {f, 6});
  write_npy(dir + "/ring_3.npy", in.ring_3, {f, 12});
  write_npy(dir + "/uv_grid.npy", in.uv_grid, {f, kGridSize, kGridSize, 3});
  write_npy(dir + "/texture.npy", in.texture, {3, in.texture_height, in.texture_width});
}

}  // namespace texsal
