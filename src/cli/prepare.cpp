// texsal prepare MESH -o DIR: the published network's inputs as .npy files
// (names and shapes of tests/data/reference/spot/inputs/), for Python users and for checking.
#include <cstdio>
#include <string>

#include "cli/commands.h"
#include "texsal/mesh/mesh_io.h"
#include "texsal/mesh/topology.h"
#include "texsal/texture/network_inputs.h"

namespace texsal::cli {

namespace {
struct PrepareArgs {
  std::string mesh;
  std::string out_dir;
  int texture_size = 1024;
  bool imagenet = false;
  bool allow_degenerate = false;
};
}  // namespace

namespace {
void add_prepare_command(CLI::App& app) {
  auto a = std::make_shared<PrepareArgs>();
  CLI::App* cmd = app.add_subcommand(
      "prepare",
      "Write the network inputs (centers, normals, corners, neighbors, rings, uv_grid, "
      "texture) as NumPy .npy files");
  cmd->add_option("mesh", a->mesh, "Mesh file (.obj, .gltf, .glb)")->required();
  cmd->add_option("-o,--output", a->out_dir, "Output folder (created if missing)")->required();
  cmd->add_option("--texture-size", a->texture_size,
                  "Shorter side of the resized texture (the published code: 1024)")
      ->check(CLI::Range(8, 16384));
  cmd->add_flag(
      "--imagenet-normalize", a->imagenet,
      "Normalise the texture with ImageNet mean/std (the published code's train-time input)");
  cmd->add_flag("--allow-degenerate", a->allow_degenerate,
                "Accept zero-area faces (they get zero normals, as in the published code)");
  cmd->callback([a]() {
    const TexturedMesh mesh = load_mesh(a->mesh);
    const Topology topo = build_topology(mesh);
    NetworkInputOptions opt;
    opt.texture_size = a->texture_size;
    opt.imagenet_normalize = a->imagenet;
    opt.reject_degenerate = !a->allow_degenerate;
    const NetworkInputs in = prepare_network_inputs(mesh, topo, opt);
    int textured = 0;
    for (const Material& m : mesh.materials) textured += m.base_color_image != kNone;
    if (textured > 1) {
      std::fprintf(stderr,
                   "texsal: warning: %s has %d textured materials; the network reads one texture, "
                   "so '%s' is used for every face\n",
                   a->mesh.c_str(), textured, mesh.materials[in.texture_material].name.c_str());
    } else if (in.texture_material == kNone) {
      std::fprintf(stderr, "texsal: warning: %s has no texture; texture.npy is plain white\n",
                   a->mesh.c_str());
    }
    if (!topo.is_closed_manifold()) {
      std::fprintf(
          stderr,
          "texsal: warning: %s is not a closed 2-manifold (%lld boundary, %lld non-manifold "
          "edges); rings use texsal's padding rule (topology.h)\n",
          a->mesh.c_str(), static_cast<long long>(topo.num_boundary_edges),
          static_cast<long long>(topo.num_nonmanifold_edges));
    }
    write_network_inputs(in, a->out_dir);
    std::printf("wrote 9 arrays for %lld faces to %s\n", static_cast<long long>(in.num_faces),
                a->out_dir.c_str());
  });
}

}  // namespace

TEXSAL_REGISTER_COMMAND(20, add_prepare_command);

}  // namespace texsal::cli
