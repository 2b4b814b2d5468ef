// Simplifier output: why a run stopped short of its target, the result mesh, provenance,
// carried saliency and the one-line message.
#include "texsal/simplify/simplifier.h"

#include <cstdio>

namespace texsal {
namespace simplify_internal {

// Why the target was not reached: the locked vertices left, and for every edge left, the first
// check that stops its collapse. O(#E) evaluations, once.
void Simplifier::explain_stop(std::vector<int32_t>* nb) {
  auto& d = result_->stop_detail;
  Collapse c;
  for (int32_t v = 0; v < static_cast<int32_t>(p_.size()); ++v) {
    if (vertex_faces_[v].empty()) continue;
    ++d.vertices;
    d.locked_boundary += lock_reason_[v] == kLockBoundary;
    d.locked_seam += lock_reason_[v] == kLockSeam;
    d.locked_both += lock_reason_[v] == kLockBoth;
    d.locked_nonmanifold += lock_reason_[v] == kLockNonmanifold;
    neighbors(v, nb, scratch_[0]);
    for (int32_t u : *nb) {
      if (u < v) continue;
      ++d.edges;
      if (kind_[u] == Kind::kLocked && kind_[v] == Kind::kLocked) {
        ++d.edges_locked;
      } else if (!evaluate(v, u, &c, scratch_[0])) {
        ++d.edges_constrained;
      } else {
        bool ok = valid(c, scratch_[0]);
        if (!ok && c.optimal) segment_alternatives(&c, scratch_[0]);
        for (size_t i = 0; !ok && i < c.alternatives.size(); ++i) {
          place_on_segment(c.alternatives[i].second, c.alternatives[i].first, &c);
          ok = valid(c, scratch_[0]);
        }
        d.edges_invalid += !ok;  // a valid one is left only when the passes ran out
      }
    }
  }
}

void Simplifier::output(int64_t target) {
  TexturedMesh& out = result_->mesh;
  out.materials = mesh_.materials;  // the images are simplify()'s to copy
  out.source_path = mesh_.source_path;
  const int32_t nf = mesh_.num_faces();
  std::vector<int32_t> vmap(p_.size(), kNone), tmap(wedges_.size(), kNone);
  const bool uvs = !mesh_.face_uvs.empty();
  const bool colors = !mesh_.colors.empty();
  for (int32_t f = 0; f < nf; ++f) {
    if (!face_alive_[f]) continue;
    result_->provenance.push_back(f);
    for (int k = 0; k < 3; ++k) {
      const int32_t v = fv_[3 * f + k];
      if (vmap[v] == kNone) {
        vmap[v] = out.num_vertices();
        const Eigen::Vector3d p = p_[v] * diag_ + center_;
        out.positions.insert(
            out.positions.end(),
            {static_cast<float>(p.x()), static_cast<float>(p.y()), static_cast<float>(p.z())});
        if (colors)
          for (int j = 0; j < 3; ++j) out.colors.push_back(mesh_.colors[3 * rep_[v] + j]);
      }
      out.faces.push_back(vmap[v]);
      if (uvs) {
        const int32_t w = fw_[3 * f + k];
        if (wedges_[w].has_uv && tmap[w] == kNone) {
          tmap[w] = out.num_uvs();
          out.uvs.push_back(static_cast<float>(wedges_[w].uv.x()));
          out.uvs.push_back(static_cast<float>(wedges_[w].uv.y()));
        }
        out.face_uvs.push_back(wedges_[w].has_uv ? tmap[w] : kNone);
      }
    }
    if (!mesh_.face_materials.empty()) out.face_materials.push_back(mesh_.face_materials[f]);
  }
  const int64_t got = out.num_faces();
  result_->stop_reason = got <= target ? StopReason::kTargetReached : StopReason::kNoValidCollapse;
  char buf[1024];
  if (result_->stop_reason == StopReason::kTargetReached) {
    std::snprintf(buf, sizeof buf, "simplified %lld -> %lld faces (target %lld)",
                  static_cast<long long>(result_->input_faces), static_cast<long long>(got),
                  static_cast<long long>(target));
  } else {
    const auto& d = result_->stop_detail;
    const int64_t locked = d.locked_boundary + d.locked_seam + d.locked_both + d.locked_nonmanifold;
    std::snprintf(
        buf, sizeof buf,
        "stopped at %lld faces (target %lld, %.1f %% over): of the %lld vertices left, "
        "%lld are locked (%lld on open boundaries, %lld UV-seam or material corners and "
        "ends, %lld where a seam meets a boundary, %lld non-manifold); of the %lld edges "
        "left, %lld join two locked vertices, %lld would move a seam, material or "
        "boundary curve off itself, %lld would fold, flip or pinch the surface%s",
        static_cast<long long>(got), static_cast<long long>(target),
        100.0 * static_cast<double>(got - target) / static_cast<double>(target),
        static_cast<long long>(d.vertices), static_cast<long long>(locked),
        static_cast<long long>(d.locked_boundary), static_cast<long long>(d.locked_seam),
        static_cast<long long>(d.locked_both), static_cast<long long>(d.locked_nonmanifold),
        static_cast<long long>(d.edges), static_cast<long long>(d.edges_locked),
        static_cast<long long>(d.edges_constrained), static_cast<long long>(d.edges_invalid),
        opt_.lock_boundary && d.locked_boundary + d.locked_both > 0
            ? " (lock_boundary = false, the CLI's --unlock-boundary, lets its vertices slide)"
            : "");
  }
  result_->message = buf;

  if (!opt_.saliency.empty()) {
    result_->saliency.reserve(got);
    for (int32_t f : result_->provenance)
      result_->saliency.push_back(static_cast<float>(sal_num_[f] / sal_den_[f]));
  }
}

}  // namespace simplify_internal
}  // namespace texsal
