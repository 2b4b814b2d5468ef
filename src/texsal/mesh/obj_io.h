// Wavefront OBJ + MTL (tinyobjloader, plus a validating pre-scan of the raw text).
#pragma once

#include <string>

#include "texsal/mesh/mesh_io.h"
#include "texsal/mesh/textured_mesh.h"

namespace texsal {

/// Loads an OBJ and its MTL file(s). O(file size); two passes over the text.
///
/// Geometry: polygons are fan-triangulated in file order (v0, vi, vi+1), so face order is the
/// file's order (per-face CSV files line up with it). Per-corner texcoord indices are kept as in
/// the file (`face_uvs`, kNone where a corner has no vt; `face_uvs` is empty when no corner has
/// one). Negative indices resolve relative to the current end, as the OBJ spec says.
/// `v x y z r g b` gives `colors` (only when every vertex has a colour; clamped to [0, 1]).
/// Normals, lines, points and free-form statements are ignored.
///
/// Materials: every material of every `mtllib` file, in file order (nameless ones skipped).
/// `usemtl` selects by name (the first definition wins); faces before any usemtl, or after a
/// usemtl whose name no MTL defines (one warning), get kNone. base_color = Kd (1,1,1 when the
/// material has no Kd, so a texture is shown unscaled) with alpha = d, or 1 - Tr. `map_Kd`
/// options: -o u [v [w]] -> uv_transform.offset, -s u [v [w]] -> uv_transform.scale,
/// -clamp on -> kClampToEdge on both axes. Texture and mtllib paths may use '\' separators; a
/// relative texture path is resolved against the MTL's folder (falling back to the bare file
/// name there, for exporters that wrote absolute paths). Materials that share one image file
/// share one `images` entry (images are in order of first reference).
///
/// Errors (one line each, "<file>:<line>: what; how to fix"):
///  - missing or unreadable file: IOError;
///  - binary data, garbage, truncated lines (too few coordinates or corners, empty index
///    fields), index 0, indices out of range, polygons of more than 255 corners, non-finite
///    coordinates (nan, inf, beyond float range), a file without faces: InvalidInputError;
///  - a texture image that is missing (IOError) or undecodable (InvalidInputError), named with
///    its MTL, line, material and path, when `options.require_images`; otherwise the texture
///    is dropped with one warning line on stderr. Unused materials only ever warn.
///  - a missing MTL file: IOError when `options.load_images && options.require_images` and the
///    OBJ has usemtl statements (its textures would be silently lost); otherwise one warning
///    and the faces get no material.
/// tinyobjloader's own warnings are printed to stderr ("texsal: warning: <file>: ..."), except
/// those that the checks above already report more precisely.
TexturedMesh load_obj(const std::string& path, const LoadOptions& options = {});

/// Writes OBJ + MTL (`<stem>.mtl` beside it, only when the mesh has materials) and copies each
/// image referenced by a material next to the OBJ: the original encoded bytes when known, else a
/// PNG (extension .png). Image file names are the images' names, made unique. Files are written
/// images first, then MTL, then OBJ, each atomically. Coordinates are written with the shortest
/// representation that reads back to the same float, so load_obj(save_obj(m)) gives the same
/// positions, faces (same order), UVs, colours, materials and images.
/// OBJ cannot express UV rotation, mirrored repeat or per-axis wrap modes: those are written as
/// repeat / no rotation, with a warning. Material names are made unique and whitespace-free. Runs
/// of kNone faces after a material are written under `usemtl texsal:no-material`, which load_obj
/// reads back as kNone. Throws InvalidInputError if the mesh fails validate(), IOError on
/// write failure.
void save_obj(const TexturedMesh& mesh, const std::string& path);

}  // namespace texsal
