// glTF 2.0 (.gltf with external or embedded buffers/images, and .glb), via tinygltf.
#pragma once

#include <string>

#include "texsal/mesh/mesh_io.h"
#include "texsal/mesh/textured_mesh.h"

namespace texsal {

/// Loads the default scene (or scene 0, or every root node if there is no scene) as one mesh.
///
/// Geometry: node transforms applied (matrix, or T * R * S), each mesh instance expanded (a mesh
/// used by two nodes appears twice), TRIANGLES / TRIANGLE_STRIP / TRIANGLE_FAN primitives
/// (indexed or not; u8/u16/u32 indices; byteStride; sparse accessors; KHR_mesh_quantization ints).
/// Point and line primitives are skipped with one warning on stderr; strip/fan triangles that
/// repeat an index are dropped. A transform with negative determinant swaps two corners of each
/// face so that faces stay counter-clockwise = front. Skinned meshes are posed at rest (linear
/// blend skinning with the nodes' own TRS, the skinned node's transform ignored, as glTF says);
/// morph targets are applied at their default weights.
///
/// Face order (docs/design.md): scene root nodes in order, depth first (a node's mesh, then its
/// children in order), primitives in order, triangles in index order. Vertices are not shared
/// across primitives or instances: each glTF vertex of each instance is one texsal vertex (weld
/// later). `uvs` has one entry per glTF vertex, `face_uvs` = the face's vertex indices into them,
/// kNone for primitives without the TEXCOORD_n their material uses; `face_uvs` is empty when no
/// primitive has UVs.
///
/// UV convention: glTF's v points down; texsal stores v = 1 - v_gltf (v up, texture/sampling.h).
///
/// Materials: every glTF material, in file order (index = glTF index), then one material named
/// "default" for primitives without one (only if needed). baseColorFactor, baseColorTexture with
/// sampler wrapS/wrapT (REPEAT, CLAMP_TO_EDGE, MIRRORED_REPEAT), texCoord (selects TEXCOORD_n) and
/// KHR_texture_transform (its texCoord overrides). Images: one `images` entry per glTF image used
/// as a base colour (shared by materials), in order of first use by materials 0, 1, ...; decoded
/// with decode_image, original bytes kept in Image::encoded. Other textures are not loaded.
/// COLOR_0 (float or normalised u8/u16, VEC3 or VEC4, alpha dropped) -> `colors`, white for
/// primitives without it; `colors` stays empty when no primitive has it.
///
/// KHR_texture_transform is defined on glTF's v-down coordinates: t' = o + R_g(r) (s * t) with
/// R_g(r) = [[cos r, sin r], [-sin r, cos r]] (what the spec's example and viewers do). texsal
/// keeps the UVs untransformed and stores the same map in its v-up space, i.e. the conjugate by
/// v -> 1 - v: UvTransform{offset = (ox + sin(r) sy, 1 - oy - cos(r) sy), rotation = r,
/// scale = (sx, sy)}, applied as uv' = offset + [[cos r, -sin r], [sin r, cos r]] (scale * uv)
/// (texture/sampling.cpp). Sampling a texsal UV with it hits exactly the texel glTF's viewers hit.
///
/// Errors (one line: file, place such as "mesh 2 primitive 0 POSITION (accessor 7)", fix):
/// IOError for a missing file, a missing external .bin, or a missing base colour image when
/// options.require_images (else a warning and the texture is dropped; images of materials no
/// primitive uses are never required); InvalidInputError for truncated GLB, bytes that are not
/// glTF (tinygltf's message is included), out-of-range indices or accessors, accessors that read
/// past their buffer view, non-finite positions, Draco/meshopt compression. Accessor ranges are
/// checked before any read. Warnings go to stderr, once each.
TexturedMesh load_gltf(const std::string& path, const LoadOptions& options = {});

/// Writes a binary glTF 2.0: one mesh, one node, one primitive per run of consecutive faces with
/// the same material (so the face order is kept: per-face values still line up; materials that
/// interleave give several primitives). Within a primitive a glTF vertex is made per distinct
/// (position index, uv index) pair of its corners (corners with different UVs are split, as glTF
/// needs). POSITION (float, with min/max), TEXCOORD_0 (v flipped back to v-down; omitted for a run
/// without UVs, (0, 0) for its kNone corners), COLOR_0 (float VEC3) if `colors`, u32 indices.
/// Every material is written in order (baseColorFactor, metallic 0, roughness 1); a textured one
/// gets its sampler wrap modes and, if its uv_transform is not identity, KHR_texture_transform
/// (listed in extensionsRequired). Images used by materials are embedded in the binary buffer
/// with their original encoded bytes (encoded_bytes()). Faces with kNone material are written
/// without material and load back with the "default" material. Validates the mesh first; writes
/// atomically (AtomicFile).
///
/// load_gltf(save_glb(m)) gives m's face count, face order, corner positions, corner UVs
/// (within 1e-6), materials and images.
void save_glb(const TexturedMesh& mesh, const std::string& path);

}  // namespace texsal
