// PointNet segmentation (Qi et al., CVPR 2017) as the paper's Table 1 compares it, after the
// PyTorch code it used: yanx27/Pointnet_Pointnet2_pytorch, models/pointnet_sem_seg.py (get_model)
// and models/pointnet_utils.py (PointNetEncoder, STN3d, STNkd). Parameter and buffer names are that
// code's state_dict names ("feat.stn.conv1.weight", "feat.fstn.fc3.bias", "conv4.weight", ...), so
// its torch.save(model.state_dict()) checkpoints load 1:1 when it is built with the same channel
// count (the reference's get_model hard-codes channel=9; texsal's C is 6 for point_features
// "normal", 3 for "xyz").
//
// Contract (model_base.h): the points are the face centres of the packed batch, input channels
// [xyz, normal] (or xyz alone) in that order; forward_batch gives [1,N], one value per face.
//  - Input T-Net (STN3d) on all C channels -> a 3x3 matrix per mesh, applied to xyz only (row
//    vector times matrix, as the reference); the other channels pass through.
//  - conv C->64 (BN, ReLU) -> feature T-Net (STNkd, k = 64) -> 64x64 matrix per mesh applied to
//    the point features -> conv 64->128 (BN, ReLU) -> conv 128->1024 (BN) -> max over the mesh's
//    points, tiled and concatenated before the 64-d point features (1088 channels).
//  - The stage feature (model.h) is appended to those 1088 channels; head 1088(+S)->512->256->128
//    (conv1d, BN, ReLU) -> 128->1. The output is the raw last conv (per-face regression): the
//    reference's log_softmax over classes is not applied.
// Every max pool (both T-Nets' and the global one) is per mesh; BatchNorm sees all points of the
// batch. The T-Nets' fully connected BatchNorms (bn4, bn5) normalise over the batch's meshes: with
// one mesh in training mode (PyTorch refuses a batch of one; the reference trains with
// drop_last=True, batch 16, so it never meets one) they normalise with their running statistics
// and leave them unchanged. Eval mode is exactly the reference's.
// The reference's loss adds 0.001 * mean over meshes of ||A A^T - I||_F for the feature transform
// A (pointnet_utils.py feature_transform_reguliarzer): last_feature_transform keeps A of the last
// forward and feature_transform_regularizer() computes that term; regularization_loss() gives the
// trainer 0.001 times it in training.
#include <string>
#include <vector>

#include "texsal/mesh/error.h"
#include "texsal/nn/model.h"

namespace texsal::nn {

namespace {

namespace tnn = torch::nn;

tnn::Conv1d pointwise(int64_t in, int64_t out) {
  return tnn::Conv1d(tnn::Conv1dOptions(in, out, 1));
}

// [1,C,N] -> [S,C]: the maximum over each mesh's points (torch.max(x, 2) of the reference, whose
// gradient goes to one point per channel).
torch::Tensor segment_max(const torch::Tensor& x, const std::vector<int64_t>& segments) {
  if (segments.size() == 1) return std::get<0>(x.max(2));
  std::vector<torch::Tensor> parts;
  int64_t offset = 0;
  for (const int64_t n : segments) {
    parts.push_back(std::get<0>(x.narrow(2, offset, n).max(2)));
    offset += n;
  }
  return torch::cat(parts, 0);
}

// x [1,k,N] channels of the packed points, m [S,k,k] one matrix per mesh -> [1,k,N]: each point's
// row vector times its mesh's matrix (the reference's bmm(x^T, trans)).
torch::Tensor transform_points(const torch::Tensor& x, const torch::Tensor& m,
                               const std::vector<int64_t>& segments) {
  std::vector<torch::Tensor> parts;
  int64_t offset = 0;
  for (size_t s = 0; s < segments.size(); ++s) {
    const torch::Tensor xs = x.narrow(2, offset, segments[s]).transpose(1, 2);  // [1,n,k]
    parts.push_back(torch::bmm(xs, m.narrow(0, static_cast<int64_t>(s), 1)).transpose(1, 2));
    offset += segments[s];
  }
  return parts.size() == 1 ? parts[0] : torch::cat(parts, 2);
}

// g [S,C] -> [1,C,N]: each mesh's row repeated over its points.
torch::Tensor tile_segments(const torch::Tensor& g, const std::vector<int64_t>& segments) {
  std::vector<torch::Tensor> parts;
  for (size_t s = 0; s < segments.size(); ++s)
    parts.push_back(
        g[static_cast<int64_t>(s)].view({1, -1, 1}).expand({1, g.size(1), segments[s]}));
  return parts.size() == 1 ? parts[0] : torch::cat(parts, 2);
}

// The reference's STN3d (k = 3, on all `in` input channels) and STNkd (in = k): pointwise convs
// 64, 128, 1024 (BN, ReLU), max per mesh, FC 512, 256 (BN, ReLU), FC k*k, plus the identity.
class TNetImpl : public tnn::Module {
 public:
  TNetImpl(int64_t in, int64_t k, const NetworkConfig& c) : k_(k) {
    conv1 = register_module("conv1", pointwise(in, c.channels(64)));
    conv2 = register_module("conv2", pointwise(c.channels(64), c.channels(128)));
    conv3 = register_module("conv3", pointwise(c.channels(128), c.channels(1024)));
    fc1 = register_module("fc1", tnn::Linear(c.channels(1024), c.channels(512)));
    fc2 = register_module("fc2", tnn::Linear(c.channels(512), c.channels(256)));
    fc3 = register_module("fc3", tnn::Linear(c.channels(256), k * k));
    bn1 = register_module("bn1", tnn::BatchNorm1d(c.channels(64)));
    bn2 = register_module("bn2", tnn::BatchNorm1d(c.channels(128)));
    bn3 = register_module("bn3", tnn::BatchNorm1d(c.channels(1024)));
    bn4 = register_module("bn4", tnn::BatchNorm1d(c.channels(512)));
    bn5 = register_module("bn5", tnn::BatchNorm1d(c.channels(256)));
  }

  /// x [1,in,N] -> [S,k,k], one matrix per mesh of `segments`.
  torch::Tensor forward(const torch::Tensor& x, const std::vector<int64_t>& segments) {
    torch::Tensor h = torch::relu(bn1(conv1(x)));
    h = torch::relu(bn2(conv2(h)));
    h = torch::relu(bn3(conv3(h)));
    h = segment_max(h, segments);  // [S,1024]
    h = torch::relu(mesh_batch_norm(bn4, fc1(h)));
    h = torch::relu(mesh_batch_norm(bn5, fc2(h)));
    h = fc3(h) + torch::eye(k_, h.options()).view({1, k_ * k_});
    return h.view({-1, k_, k_});
  }

  tnn::Conv1d conv1{nullptr}, conv2{nullptr}, conv3{nullptr};
  tnn::Linear fc1{nullptr}, fc2{nullptr}, fc3{nullptr};
  tnn::BatchNorm1d bn1{nullptr}, bn2{nullptr}, bn3{nullptr}, bn4{nullptr}, bn5{nullptr};

 private:
  // BatchNorm over the batch's meshes; a batch of one mesh in training uses the running
  // statistics (without updating them), since batch statistics of one value are undefined.
  torch::Tensor mesh_batch_norm(tnn::BatchNorm1d& bn, const torch::Tensor& h) {
    if (!is_training() || h.size(0) > 1) return bn(h);
    return torch::batch_norm(h, bn->weight, bn->bias, bn->running_mean, bn->running_var,
                             /*training=*/false, /*momentum=*/0.0, bn->options.eps(),
                             at::globalContext().userEnabledCuDNN());
  }

  int64_t k_;
};
TORCH_MODULE(TNet);

// The reference's PointNetEncoder(global_feat=False, feature_transform=True, channel=C).
class PointNetEncoderImpl : public tnn::Module {
 public:
  PointNetEncoderImpl(int64_t in, const NetworkConfig& c) {
    stn = register_module("stn", TNet(in, 3, c));
    conv1 = register_module("conv1", pointwise(in, c.channels(64)));
    conv2 = register_module("conv2", pointwise(c.channels(64), c.channels(128)));
    conv3 = register_module("conv3", pointwise(c.channels(128), c.channels(1024)));
    bn1 = register_module("bn1", tnn::BatchNorm1d(c.channels(64)));
    bn2 = register_module("bn2", tnn::BatchNorm1d(c.channels(128)));
    bn3 = register_module("bn3", tnn::BatchNorm1d(c.channels(1024)));
    fstn = register_module("fstn", TNet(c.channels(64), c.channels(64), c));
    out_channels = c.channels(1024) + c.channels(64);
  }

  /// x [1,C,N] -> [1,1088,N] (global feature, then point feature); the two transforms in
  /// `trans` [S,3,3] and `trans_feat` [S,64,64].
  torch::Tensor forward(const torch::Tensor& x, const std::vector<int64_t>& segments,
                        torch::Tensor& trans, torch::Tensor& trans_feat) {
    trans = stn(x, segments);
    torch::Tensor h = transform_points(x.narrow(1, 0, 3), trans, segments);
    if (x.size(1) > 3) h = torch::cat({h, x.narrow(1, 3, x.size(1) - 3)}, 1);
    h = torch::relu(bn1(conv1(h)));
    trans_feat = fstn(h, segments);
    const torch::Tensor point_feature = transform_points(h, trans_feat, segments);
    h = torch::relu(bn2(conv2(point_feature)));
    h = bn3(conv3(h));
    return torch::cat({tile_segments(segment_max(h, segments), segments), point_feature}, 1);
  }

  TNet stn{nullptr}, fstn{nullptr};
  tnn::Conv1d conv1{nullptr}, conv2{nullptr}, conv3{nullptr};
  tnn::BatchNorm1d bn1{nullptr}, bn2{nullptr}, bn3{nullptr};
  int64_t out_channels = 0;
};
TORCH_MODULE(PointNetEncoder);

// The reference's get_model with num_class = 1, without the log_softmax.
class PointNetSegImpl : public SaliencyModelImpl {
 public:
  explicit PointNetSegImpl(const NetworkConfig& config) : config_(config) {
    feat = register_module("feat", PointNetEncoder(config.point_channels(), config));
    stage = StageFeature(config);
    const int64_t in = feat->out_channels + stage->channels();
    conv1 = register_module("conv1", pointwise(in, config.channels(512)));
    conv2 = register_module("conv2", pointwise(config.channels(512), config.channels(256)));
    conv3 = register_module("conv3", pointwise(config.channels(256), config.channels(128)));
    conv4 = register_module("conv4", pointwise(config.channels(128), 1));
    bn1 = register_module("bn1", tnn::BatchNorm1d(config.channels(512)));
    bn2 = register_module("bn2", tnn::BatchNorm1d(config.channels(256)));
    bn3 = register_module("bn3", tnn::BatchNorm1d(config.channels(128)));
    register_module("stage", stage);
  }

  torch::Tensor forward_batch(const ModelBatch& batch) override {
    const NetInputs& in = batch.net;
    const std::vector<int64_t>& segments = in.segments;
    check_inputs(in);
    torch::Tensor x = in.centers;
    if (config_.point_channels() == 6) x = torch::cat({in.centers, in.normals}, 1);
    torch::Tensor h = feat(x, segments, last_input_transform, last_feature_transform);
    h = with_stage_feature(h, stage, in);
    h = torch::relu(bn1(conv1(h)));
    h = torch::relu(bn2(conv2(h)));
    h = torch::relu(bn3(conv3(h)));
    return conv4(h).squeeze(1);  // [1,N]
  }

  /// The reference's feature_transform_reguliarzer of the last forward: mean over its meshes of
  /// ||A A^T - I||_F (the reference's loss weights it by 0.001).
  torch::Tensor feature_transform_regularizer() const {
    const torch::Tensor& a = last_feature_transform;
    const torch::Tensor eye = torch::eye(a.size(1), a.options()).unsqueeze(0);
    return torch::frobenius_norm(torch::bmm(a, a.transpose(1, 2)) - eye, {1, 2}).mean();
  }

  torch::Tensor regularization_loss() const override {
    if (!is_training() || !last_feature_transform.defined()) return {};
    return 0.001 * feature_transform_regularizer();
  }

  PointNetEncoder feat{nullptr};
  tnn::Conv1d conv1{nullptr}, conv2{nullptr}, conv3{nullptr}, conv4{nullptr};
  tnn::BatchNorm1d bn1{nullptr}, bn2{nullptr}, bn3{nullptr};
  StageFeature stage{nullptr};
  /// The input ([S,3,3]) and feature ([S,64,64]) transforms of the last forward, one per mesh.
  torch::Tensor last_input_transform, last_feature_transform;

 private:
  void check_inputs(const NetInputs& in) const {
    if (!in.centers.defined() || in.centers.dim() != 3 || in.centers.size(0) != 1 ||
        in.centers.size(1) != 3)
      throw InvalidInputError("pointnet needs packed face centres [1,3,N]");
    const int64_t n = in.centers.size(2);
    int64_t total = 0;
    for (const int64_t s : in.segments) {
      if (s < 1) throw InvalidInputError("pointnet: a mesh of the batch has no faces");
      total += s;
    }
    if (in.segments.empty() || total != n)
      throw InvalidInputError("pointnet: the batch's segments add up to " + std::to_string(total) +
                              " faces, its centres hold " + std::to_string(n));
    if (config_.point_channels() == 6 &&
        (!in.normals.defined() || in.normals.sizes() != in.centers.sizes()))
      throw InvalidInputError("pointnet with point_features \"normal\" needs normals [1,3,N]");
    if (is_training() && n < 2)
      throw InvalidInputError(
          "pointnet cannot train on a batch of " + std::to_string(n) +
          " face: its BatchNorm needs at least 2 points; batch it with other meshes");
  }

  NetworkConfig config_;
};

}  // namespace

SaliencyModel make_pointnet(const NetworkConfig& config) {
  return std::make_shared<PointNetSegImpl>(config);
}

}  // namespace texsal::nn
