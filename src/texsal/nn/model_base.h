// What every model takes and is: the packed batch of network inputs and the model interface
// (model.h holds the registry). Includes <torch/torch.h>: only src/texsal/nn may include this.
#pragma once

#include <torch/torch.h>

#include <memory>
#include <vector>

namespace texsal::nn {

/// Inputs of one forward pass, channel-first as the published training script feeds them.
struct NetInputs {
  torch::Tensor centers;    ///< [B,3,F] f32
  torch::Tensor normals;    ///< [B,3,F] f32
  torch::Tensor corners;    ///< [B,9,F] f32
  torch::Tensor neighbors;  ///< [B,F,3] i64, edge order v0v1, v1v2, v2v0
  torch::Tensor ring_1;     ///< [B,F,3] i64
  torch::Tensor ring_2;     ///< [B,F,6] i64
  torch::Tensor ring_3;     ///< [B,F,12] i64
  torch::Tensor texture;    ///< [B,3,H,W] f32, rows flipped (row 0 = v 0)
  torch::Tensor uv_grid;    ///< [B,F,9,9,3] f32, grid_sample coordinates, z = 0
  torch::Tensor colors;     ///< [B,3,F] f32 per-face colour (the "color" stage only)

  /// A packed batch of meshes of any face counts: B = 1, the meshes' faces one after another
  /// (neighbour and ring indices offset accordingly), `segments` their face counts and
  /// `textures` their [1,3,H,W] textures. Every BatchNorm then sees the statistics over all faces
  /// (pixels) of all meshes, as the published [B,...] batch does when the counts are equal;
  /// convolutions along the face axis and over textures run per mesh. Empty: an ordinary batch.
  std::vector<int64_t> segments;
  std::vector<torch::Tensor> textures;

  NetInputs to(const torch::Device& device) const;
};

/// A model's per-mesh preprocessing beyond NetworkInputs (sampling levels, neighbour lists, ring
/// samples): torch-free data computed once per mesh from its NetworkInputs and kept with the
/// sample. It must not depend on the mesh's orientation (training rotates the inputs after it).
struct ModelPrep {
  virtual ~ModelPrep() = default;
};

/// One packed batch (NetInputs::segments): the meshes' faces one after another.
///  - net.centers, normals, corners: [1,3|3|9,N] f32 (rotated when augmenting);
///  - net.neighbors, ring_1/2/3: [1,N,3|3|6|12] i64, already offset to the packed face ids;
///  - net.colors [1,3,N] at the "color" stage; net.textures (one [1,3,H,W] per mesh) and
///    net.uv_grid [1,N,9,9,3] at the "texture" stage;
///  - net.segments: the meshes' face counts (always set, also for one mesh);
///  - prep: one entry per mesh (nullptr for models without preprocessing).
struct ModelBatch {
  NetInputs net;
  std::vector<std::shared_ptr<const ModelPrep>> prep;
};

/// Every model. Parameter and buffer names are the reference implementation's state_dict names
/// wherever one exists (docs/models.md), so its torch.save checkpoints load as they are.
class SaliencyModelImpl : public torch::nn::Module {
 public:
  /// [1,N]: one value per face of the packed batch, in its face order.
  virtual torch::Tensor forward_batch(const ModelBatch& batch) = 0;
  /// The model's own regularisation term of the last training forward, already weighted, which
  /// the trainer adds to the loss (PointNet's feature-transform term); undefined for none.
  virtual torch::Tensor regularization_loss() const { return {}; }
};
using SaliencyModel = std::shared_ptr<SaliencyModelImpl>;

}  // namespace texsal::nn
