#include "texsal/mesh/weld.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include "texsal/mesh/error.h"

namespace texsal {
namespace {

// Open-addressing hash map from 64-bit keys to int32 values (linear probing, no erase, fixed
// capacity of at least twice the number of keys, so probes stay short). Several times faster than
// std::unordered_map here: no node allocations, one flat array.
class FlatIndexMap {
 public:
  // Values must be >= 0: a negative value marks an empty slot.
  static constexpr int32_t kEmpty = -1;

  // `max_keys` is an upper bound on the number of distinct keys that will be inserted.
  explicit FlatIndexMap(size_t max_keys) {
    size_t capacity = 16;
    while (capacity < 2 * max_keys) capacity *= 2;
    mask_ = capacity - 1;
    keys_.resize(capacity);
    values_.assign(capacity, kEmpty);
  }

  // The value slot of `key`; a new key gets a slot holding kEmpty for the caller to fill.
  int32_t& operator[](uint64_t key) {
    size_t i = mix(key) & mask_;
    while (values_[i] != kEmpty && keys_[i] != key) i = (i + 1) & mask_;
    keys_[i] = key;
    return values_[i];
  }

  // The value of `key`, or kEmpty.
  int32_t find(uint64_t key) const {
    size_t i = mix(key) & mask_;
    while (values_[i] != kEmpty) {
      if (keys_[i] == key) return values_[i];
      i = (i + 1) & mask_;
    }
    return kEmpty;
  }

 private:
  // splitmix64 finaliser: packed cell coordinates are far from uniform.
  static uint64_t mix(uint64_t x) {
    x ^= x >> 30;
    x *= 0xbf58476d1ce4e5b9ull;
    x ^= x >> 27;
    x *= 0x94d049bb133111ebull;
    x ^= x >> 31;
    return x;
  }

  size_t mask_ = 0;
  std::vector<uint64_t> keys_;
  std::vector<int32_t> values_;
};

// Hash key of a grid cell. Distinct cells may share a key: their candidate lists are then merged,
// which costs a few distance tests but never changes the result.
uint64_t cell_key(int64_t x, int64_t y, int64_t z) {
  return static_cast<uint64_t>(x) + 0x9e3779b97f4a7c15ull * static_cast<uint64_t>(y) +
         0xc2b2ae3d27d4eb4full * static_cast<uint64_t>(z);
}

std::string source_name(const TexturedMesh& mesh) {
  return mesh.source_path.empty() ? std::string("mesh") : mesh.source_path;
}

static_assert(kNone == FlatIndexMap::kEmpty, "cell lists end with the map's empty value");

}  // namespace

WeldResult weld_positions(const TexturedMesh& mesh, const WeldOptions& options) {
  const int32_t nv = mesh.num_vertices();
  for (int32_t v = 0; v < nv; ++v) {
    for (int k = 0; k < 3; ++k) {
      if (!std::isfinite(mesh.positions[3 * v + k])) {
        throw InvalidInputError(source_name(mesh) + ": vertex " + std::to_string(v + 1) +
                                " has a non-finite coordinate (nan or inf); fix or remove it");
      }
    }
  }

  const auto [lo, hi] = bounding_box(mesh);
  const double diag = (hi - lo).norm();
  const double tol = std::max(0.0, options.relative_tolerance) * diag;
  const double tol2 = tol * tol;
  // Cells at least as large as the tolerance, so a tolerance ball reaches at most the adjacent cell
  // on each axis. Up to 16x larger, so that the ball usually stays inside its cell (about 1.4 cell
  // probes per vertex), but no larger than the typical vertex spacing of a surface: then a cell
  // holds only a few representatives even where vertices crowd (they are pairwise farther apart
  // than the tolerance). The floor keeps cell indices below 1e12.
  const double spacing = 0.5 * diag / std::sqrt(static_cast<double>(std::max(nv, 1)));
  double h = std::max({tol * (1.0 + 1e-6), std::min(spacing, 16.0 * tol), 1e-12 * diag});
  if (!(h > 0.0) || !std::isfinite(h)) h = 1.0;
  // Slack for the "ball leaves the cell" test: the cell coordinate (p - lo) / h carries a rounding
  // error of about 2^-52 (diag / h) cells, so near-ties still probe the neighbour.
  const double reach = tol + 1e-9 * h + 1e-15 * diag;

  WeldResult result;
  result.vertex_map.resize(nv);
  FlatIndexMap cells(static_cast<size_t>(nv));
  std::vector<double> rep_pos;        // welded id -> representative position (x, y, z)
  std::vector<int32_t> next_in_cell;  // welded id -> next welded id in the same cell, or kNone
  rep_pos.reserve(3 * static_cast<size_t>(nv));
  next_in_cell.reserve(nv);

  for (int32_t v = 0; v < nv; ++v) {
    const double p[3] = {mesh.positions[3 * v], mesh.positions[3 * v + 1],
                         mesh.positions[3 * v + 2]};
    int64_t cell[3];
    int from[3], to[3];
    for (int a = 0; a < 3; ++a) {
      const double g = (p[a] - lo[a]) / h;
      cell[a] = std::max<int64_t>(0, static_cast<int64_t>(std::floor(g)));
      const double below = (g - static_cast<double>(cell[a])) * h;  // distance to the lower face
      from[a] = (below <= reach && cell[a] > 0) ? -1 : 0;
      to[a] = (h - below <= reach) ? 1 : 0;
    }

    int32_t best = kNone;
    double best_d2 = std::numeric_limits<double>::infinity();
    for (int dz = from[2]; dz <= to[2]; ++dz) {
      for (int dy = from[1]; dy <= to[1]; ++dy) {
        for (int dx = from[0]; dx <= to[0]; ++dx) {
          int32_t w = cells.find(cell_key(cell[0] + dx, cell[1] + dy, cell[2] + dz));
          for (; w != kNone; w = next_in_cell[w]) {
            const double* q = &rep_pos[3 * static_cast<size_t>(w)];
            const double d2 = (p[0] - q[0]) * (p[0] - q[0]) + (p[1] - q[1]) * (p[1] - q[1]) +
                              (p[2] - q[2]) * (p[2] - q[2]);
            if (d2 <= tol2 && (d2 < best_d2 || (d2 == best_d2 && w < best))) {
              best = w;
              best_d2 = d2;
            }
          }
        }
      }
    }
    if (best == kNone) {
      best = static_cast<int32_t>(next_in_cell.size());
      int32_t& head = cells[cell_key(cell[0], cell[1], cell[2])];
      next_in_cell.push_back(head);  // kEmpty == kNone: the list ends there
      head = best;
      rep_pos.insert(rep_pos.end(), p, p + 3);
    }
    result.vertex_map[v] = best;
  }
  result.num_welded = static_cast<int32_t>(next_in_cell.size());

  const int32_t nf = mesh.num_faces();
  result.faces.resize(3 * static_cast<size_t>(nf));
  for (int32_t f = 0; f < nf; ++f) {
    for (int c = 0; c < 3; ++c) {
      const int32_t v = mesh.faces[3 * f + c];
      if (v < 0 || v >= nv) {
        throw InvalidInputError(
            source_name(mesh) + ": face " + std::to_string(f) + " references vertex " +
            std::to_string(v + 1) + " but the mesh has " + std::to_string(nv) +
            " vertices (1-based); the file is truncated or its indices are wrong");
      }
      result.faces[3 * f + c] = result.vertex_map[v];
    }
  }
  return result;
}

}  // namespace texsal
