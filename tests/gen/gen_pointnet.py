#!/usr/bin/env python3
"""Weight-compatibility vectors of texsal's `pointnet` model (src/texsal/nn/models/pointnet.cpp).

The reference is the PointNet segmentation code the paper's Table 1 used,
yanx27/Pointnet_Pointnet2_pytorch (models/pointnet_sem_seg.py get_model, models/pointnet_utils.py).
It is read from a checkout given on the command line and is never copied into texsal:

    git clone https://github.com/yanx27/Pointnet_Pointnet2_pytorch /tmp/Pointnet_Pointnet2_pytorch
    git -C /tmp/Pointnet_Pointnet2_pytorch checkout eb64fe0b4c24055559cea26299cb485dcb43d8dd
    /usr/bin/python3 tests/gen/gen_pointnet.py /tmp/Pointnet_Pointnet2_pytorch

(Debian 12's python3-torch 1.13 and numpy; gzip on PATH.) What it does:
  - prints the reference's trainable parameter counts at C = 3, 6 and 9 input channels (get_model
    itself hard-codes channel=9; texsal's C is 6 for point_features "normal", 3 for "xyz");
  - builds get_model(num_class=1) with its encoder at channel=6, draws seeded weights that gzip
    well (small integers k in [-7, 7] times a power of two near the default init's range),
    randomises every BatchNorm's running statistics around the statistics of the layer's input
    on the mesh (so eval-mode BatchNorm is far from the identity), and saves
    torch.save(model.state_dict()) as weights.pt.gz (gzip -9 -n);
  - runs the reference's own forward in eval mode on Spot (5,856 faces): the points are
    [face centre, unit normal] read from tests/data/reference/spot/inputs/{centers,normals}.npy.gz,
    the inputs texsal's preprocessing reproduces (tests/texture/network_inputs_test.cpp) and that
    the C++ test feeds as well. The reference ends in log_softmax over its classes, which is 0 for
    one class; texsal regresses the raw last conv, so log_softmax is replaced by the identity
    while the reference forward runs. The outputs are computed in float64 (expected.csv, one %.9g
    value per face) and in float32 (their gap goes to info.json).
PointNet has no sampling and no radius decisions, so nothing random or discontinuous is left to
fix: every max pool and ReLU is continuous in its input.
"""
import argparse
import copy
import json
import math
import os
import subprocess
import sys
import tempfile

import numpy as np
import torch
import torch.nn.functional as F

from gen_common import load_npy_gz, pow2_round

HERE = os.path.dirname(os.path.abspath(__file__))
DATA = os.path.normpath(os.path.join(HERE, "..", "data"))
REFERENCE_REPO = "yanx27/Pointnet_Pointnet2_pytorch"
EXPECTED_PARAMS = {3: 3527242, 6: 3527626, 9: 3528010}  # texsal's test asserts the first two



def build(models, channel):
    model = models["seg"].get_model(1)
    # get_model hard-codes channel=9; the same encoder class at texsal's channel count.
    model.feat = models["utils"].PointNetEncoder(global_feat=False, feature_transform=True,
                                                 channel=channel)
    return model


def trainable(model):
    return sum(p.numel() for p in model.parameters() if p.requires_grad)


def quantised_weights(model, gen):
    """k * 2^-e: k uniform in [-7, 7], 2^-e = 2^-round(log2(sqrt(fan_in))) / 4 for convs and
    linears (bias at its layer's scale); BatchNorm gamma 1 + k/16, beta k/16. The last conv gets a
    quarter of that scale: float32 rounding through the 14 layers leaves about 1e-4 of the output's
    spread (4.5e-5 at full scale, std 0.37, measured against float64), and outputs of std ~0.1, the
    spread of a saliency map, keep that well inside the 1e-4 the C++ test allows."""
    with torch.no_grad():
        for module in model.modules():
            if isinstance(module, (torch.nn.Conv1d, torch.nn.Linear)):
                fan_in = module.weight[0].numel()
                scale = 2.0 ** -round(math.log2(math.sqrt(fan_in))) / 4
                for p in (module.weight, module.bias):
                    p.copy_(torch.randint(-7, 8, p.shape, generator=gen).float() * scale)
            elif isinstance(module, torch.nn.BatchNorm1d):
                module.weight.copy_(1 + torch.randint(-7, 8, module.weight.shape, generator=gen) / 16)
                module.bias.copy_(torch.randint(-7, 8, module.bias.shape, generator=gen) / 16)
        model.conv4.weight.mul_(0.25)
        model.conv4.bias.mul_(0.25)



def randomised_running_stats(model, x, gen):
    """Sets each BatchNorm's running statistics, in forward order, from the input it sees in eval
    mode: mean + k/8 std (k in [-7, 7]) and var * 2^u (u in {-1, -1/2, 0, 1/2, 1}), rounded.
    The T-Nets' fully connected BatchNorms see one value per channel for one mesh: the spread is
    then the root mean square over channels."""

    def pre_hook(module, inputs):
        h = inputs[0].detach()
        if h.dim() == 3:  # [B,C,N]: statistics over batch and points
            flat = h.transpose(0, 1).reshape(h.size(1), -1)
            mean, var = flat.mean(1), flat.var(1, unbiased=False)
        else:  # [B,C] with B = 1
            mean = h.mean(0)
            var = (h.pow(2).mean() * torch.ones_like(mean)) if h.size(0) == 1 else h.var(0)
        var = var.clamp_min(1e-4)
        k = torch.randint(-7, 8, mean.shape, generator=gen).float()
        u = torch.randint(-2, 3, mean.shape, generator=gen).float() / 2
        std = var.sqrt()
        step = torch.pow(2.0, torch.floor(torch.log2(std)) - 4)
        module.running_mean.copy_(torch.round((mean + k / 8 * std) / step) * step)
        module.running_var.copy_(pow2_round(var * torch.pow(2.0, u)))

    model.eval()
    handles = [m.register_forward_pre_hook(pre_hook) for m in model.modules()
               if isinstance(m, torch.nn.BatchNorm1d)]
    with torch.no_grad():
        model(x)
    for h in handles:
        h.remove()


class _FunctionalWithoutLogSoftmax:
    """torch.nn.functional with log_softmax as the identity (texsal regresses the raw conv)."""

    def __getattr__(self, name):
        return getattr(F, name)

    @staticmethod
    def log_softmax(x, dim=None):
        return x


def reference_forward(models, model, x):
    seg = models["seg"]
    saved = seg.F
    seg.F = _FunctionalWithoutLogSoftmax()
    try:
        with torch.no_grad():
            out, _ = model(x)  # [1,N,1]
    finally:
        seg.F = saved
    return out[0, :, 0]


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("reference", help="checkout of " + REFERENCE_REPO)
    ap.add_argument("--seed", type=int, default=11)
    ap.add_argument("--out", default=os.path.join(DATA, "models", "pointnet"))
    args = ap.parse_args()

    sys.path.insert(0, os.path.join(args.reference, "models"))
    import pointnet_sem_seg  # noqa: E402  (the reference code)
    import pointnet_utils  # noqa: E402
    models = {"seg": pointnet_sem_seg, "utils": pointnet_utils}
    try:
        commit = subprocess.run(["git", "-C", args.reference, "rev-parse", "HEAD"],
                                capture_output=True, text=True, check=True).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        commit = "unknown"

    counts = {c: trainable(build(models, c)) for c in (3, 6, 9)}
    counts_default = trainable(pointnet_sem_seg.get_model(1))
    print("reference trainable parameters: C=3 %d, C=6 %d, C=9 %d (get_model's own: %d)"
          % (counts[3], counts[6], counts[9], counts_default))
    assert counts == EXPECTED_PARAMS and counts_default == counts[9], counts

    spot = os.path.join(DATA, "reference", "spot", "inputs")
    centers = load_npy_gz(os.path.join(spot, "centers.npy.gz")).astype(np.float32)
    normals = load_npy_gz(os.path.join(spot, "normals.npy.gz")).astype(np.float32)
    points = np.concatenate([centers, normals], axis=1)  # [F,6]
    x = torch.from_numpy(points.T.copy()).unsqueeze(0)  # [1,6,F]

    torch.manual_seed(args.seed)
    gen = torch.Generator().manual_seed(args.seed)
    model = build(models, 6)
    quantised_weights(model, gen)
    randomised_running_stats(model, x, gen)

    os.makedirs(args.out, exist_ok=True)
    with tempfile.TemporaryDirectory() as tmp:
        raw = os.path.join(tmp, "weights.pt")
        torch.save(model.state_dict(), raw)
        raw_bytes = os.path.getsize(raw)
        with open(os.path.join(args.out, "weights.pt.gz"), "wb") as f:
            subprocess.run(["gzip", "-9", "-n", "-c", raw], stdout=f, check=True)
        loaded = build(models, 6)
        loaded.load_state_dict(torch.load(raw))
    loaded.eval()
    gz_bytes = os.path.getsize(os.path.join(args.out, "weights.pt.gz"))

    out32 = reference_forward(models, loaded, x).double()
    loaded64 = copy.deepcopy(loaded).double()
    out64 = reference_forward(models, loaded64, x.double())
    gap = float((out32 - out64).abs().max())
    values = out64.numpy()
    with open(os.path.join(args.out, "expected.csv"), "w") as f:
        f.writelines("%.9g\n" % v for v in values)
    info = {
        "model": "pointnet",
        "reference": REFERENCE_REPO,
        "reference_commit": commit,
        "reference_code": "models/pointnet_sem_seg.py get_model(num_class=1) with "
                          "feat = PointNetEncoder(global_feat=False, feature_transform=True, "
                          "channel=6); eval mode; log_softmax replaced by the identity",
        "mesh": "meshes/keenan-crane/spot/spot_textured.obj",
        "inputs": "reference/spot/inputs/centers.npy.gz and normals.npy.gz, channels [xyz, normal]",
        "faces": int(values.shape[0]),
        "seed": args.seed,
        "weights": "k * 2^-round(log2(sqrt(fan_in))) / 4, k uniform in [-7, 7] (conv4 at a "
                   "quarter of that); BatchNorm gamma 1 + k/16, beta k/16; running mean/var "
                   "around the layer input's statistics",
        "trainable_parameters": {"C=3": counts[3], "C=6": counts[6], "C=9": counts[9]},
        "weights_pt_bytes": raw_bytes,
        "weights_pt_gz_bytes": gz_bytes,
        "expected_dtype": "float64",
        "float32_vs_float64_max_abs": gap,
        "output_mean": float(values.mean()),
        "output_std": float(values.std()),
        "output_max_abs": float(np.abs(values).max()),
        "notes": "no sampling or radius decisions (PointNet pools over all points of the mesh)",
    }
    with open(os.path.join(args.out, "info.json"), "w") as f:
        json.dump(info, f, indent=1)
        f.write("\n")
    print("weights.pt %d bytes, weights.pt.gz %d bytes; float32 vs float64 max abs %.3g; "
          "output mean %.4f std %.4f" % (raw_bytes, gz_bytes, gap, values.mean(), values.std()))


if __name__ == "__main__":
    main()
