#include "texsal/nn/models/layers.h"

namespace texsal::nn {

namespace {

using torch::nn::BatchNorm1d;
using torch::nn::Conv1d;
using torch::nn::Conv1dOptions;
using torch::nn::ReLU;
using torch::nn::Sequential;

// oneDNN's 1x1 convolution of [1,C,N] by w [O,C,1] (+ b), called directly.
torch::Tensor dnn_conv1x1(const torch::Tensor& x, const torch::Tensor& w, const torch::Tensor& b) {
  const c10::optional<torch::Tensor> bias =
      b.defined() ? c10::optional<torch::Tensor>(b) : c10::optional<torch::Tensor>();
  return at::mkldnn_convolution(x.contiguous().unsqueeze(2), w.contiguous().unsqueeze(2), bias,
                                {0, 0}, {1, 1}, {1, 1}, 1)
      .squeeze(2);
}

// Backward: dL/dx = W^T dL/dy, a 1x1 convolution by W^T; dL/dW = dL/dy x^T, a 1x1 convolution of
// x^T ([1,N,C,1]: the faces as channels) by dL/dy ([O,N,1,1]). No bias: b has 0 elements.
class DnnConv1x1 : public torch::autograd::Function<DnnConv1x1> {
 public:
  static torch::Tensor forward(torch::autograd::AutogradContext* ctx, const torch::Tensor& x,
                               const torch::Tensor& w, const torch::Tensor& b) {
    ctx->save_for_backward({x, w});
    ctx->saved_data["bias"] = b.numel() > 0;
    return dnn_conv1x1(x, w, b.numel() > 0 ? b : torch::Tensor());
  }

  static torch::autograd::variable_list backward(torch::autograd::AutogradContext* ctx,
                                                 torch::autograd::variable_list grad_out) {
    const auto saved = ctx->get_saved_variables();
    const torch::Tensor& x = saved[0];
    const torch::Tensor& w = saved[1];
    const torch::Tensor gy = grad_out[0].contiguous();  // [1,O,N]
    const int64_t o = w.size(0), c = w.size(1), n = x.size(2);
    torch::Tensor gx, gw, gb;
    if (ctx->needs_input_grad(0))
      gx = dnn_conv1x1(gy, w.reshape({o, c}).t().unsqueeze(-1), torch::Tensor());
    if (ctx->needs_input_grad(1))
      gw = at::mkldnn_convolution(x[0].t().contiguous().view({1, n, c, 1}), gy.view({o, n, 1, 1}),
                                  c10::nullopt, {0, 0}, {1, 1}, {1, 1}, 1)
               .view({o, c, 1});
    if (ctx->saved_data["bias"].toBool() && ctx->needs_input_grad(2))
      gb = gy.sum(torch::IntArrayRef{0, 2});
    return {gx, gw, gb};
  }
};

}  // namespace

torch::Tensor conv1x1(const torch::Tensor& x, const torch::Tensor& w, const torch::Tensor& b) {
  const torch::Tensor w3 = w.dim() == 3 ? w : w.view({w.size(0), w.size(1), 1});
  if (x.is_cpu() && x.scalar_type() == torch::kFloat32 && at::hasMKLDNN())
    return DnnConv1x1::apply(x, w3, b.defined() ? b : x.new_empty({0}));  // autograd: a tensor
  return torch::conv1d(x, w3, b);
}

torch::Tensor run_pointwise(Sequential seq, torch::Tensor x) {
  for (torch::nn::AnyModule& layer : *seq) {
    if (const auto* conv = layer.ptr()->as<Conv1d>())
      x = conv1x1(x, conv->weight, conv->bias);
    else
      x = layer.forward(x);
  }
  return x;
}

Sequential pointwise_mlp(int64_t in, int64_t out) {
  return Sequential(Conv1d(Conv1dOptions(in, out, 1)), BatchNorm1d(out), ReLU());
}

Sequential per_face_head(int64_t in, const NetworkConfig& c) {
  const int64_t h1 = c.channels(256), h2 = c.channels(64);
  return Sequential(Conv1d(Conv1dOptions(in, h1, 1)), BatchNorm1d(h1), ReLU(),
                    Conv1d(Conv1dOptions(h1, h2, 1)), BatchNorm1d(h2), ReLU(),
                    Conv1d(Conv1dOptions(h2, 1, 1)));
}

}  // namespace texsal::nn
