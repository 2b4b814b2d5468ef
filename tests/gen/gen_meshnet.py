#!/usr/bin/env python3
"""Weight-compatibility vectors of texsal's `meshnet` model (src/texsal/nn/models/meshnet.cpp).

The reference is MeshNet (Feng et al., AAAI 2019) as published in iMoonLab/MeshNet
(models/MeshNet.py, models/layers.py). It is read from a checkout given on the command line and is
never copied into texsal:

    git clone https://github.com/iMoonLab/MeshNet /tmp/MeshNet
    git -C /tmp/MeshNet checkout 70f9115a121cef71f62d774088771337c3beaf4b
    /usr/bin/python3 tests/gen/gen_meshnet.py /tmp/MeshNet

(Debian 12's python3-torch 1.13 and numpy; gzip on PATH.) What it does:
  - builds the reference MeshNet with its published configuration (config/train_config.yaml:
    num_kernel 64, sigma 0.2, aggregation 'Concat') and checks its backbone parameter count;
  - adds texsal's per-face head under the name texsal gives it, `head`: Conv1d 1024->256, BN, ReLU,
    Conv1d 256->64, BN, ReLU, Conv1d 64->1 (indices 0..6), defined here, not in the reference;
  - draws seeded weights that gzip well (k in {-1, 0, 1} times a power of two near the default
    init's range, small biases; FaceKernelCorrelation's angles on a grid of pi/14), randomises every
    BatchNorm's running statistics around the statistics of the layer's input on the mesh (so
    eval-mode BatchNorm is far from the identity), and saves torch.save(state_dict) without the
    reference's classifier keys (texsal has no classifier) as weights.pt.gz (gzip -9 -n);
  - runs the reference's own forward in eval mode on Spot (5,856 faces, a closed 2-manifold, so
    no neighbour slot holds the face itself): its inputs are tests/data/reference/spot/inputs/
    {centers,corners,normals,neighbors}.npy.gz, the published preprocessing's inputs that
    texsal's preprocessing reproduces (tests/texture/network_inputs_test.cpp) and that the C++ test
    feeds as well. A forward hook takes concat_mlp's per-face output [1,1024,F] (the feature
    before the reference's max pool and classifier) and the head maps it to one value per face.
    The outputs are computed in float64 (expected.csv, one %.9g value per face) and in float32
    (their gap goes to info.json).
MeshNet in eval mode has no random choice (the face mask of its forward is for training only) and
no discontinuous decision besides ReLU and the maximum over the three neighbour pairs, both
continuous in their input.
"""
import argparse
import collections
import copy
import gzip
import io
import json
import math
import os
import subprocess
import sys
import tempfile

import numpy as np
import torch

HERE = os.path.dirname(os.path.abspath(__file__))
DATA = os.path.normpath(os.path.join(HERE, "..", "data"))
REFERENCE_REPO = "iMoonLab/MeshNet"
CONFIG = {
    "structural_descriptor": {"num_kernel": 64, "sigma": 0.2},
    "mesh_convolution": {"aggregation_method": "Concat"},
    "mask_ratio": 0.95,
    "dropout": 0.5,
    "num_classes": 40,
}
BACKBONE_PARAMS = 3585919  # the reference without its classifier; texsal's test asserts it
HEAD_PARAMS = 279553


def load_npy_gz(path):
    with gzip.open(path, "rb") as f:
        return np.load(io.BytesIO(f.read()))


def per_face_head(channels=1024):
    nn = torch.nn
    return nn.Sequential(nn.Conv1d(channels, 256, 1), nn.BatchNorm1d(256), nn.ReLU(),
                         nn.Conv1d(256, 64, 1), nn.BatchNorm1d(64), nn.ReLU(),
                         nn.Conv1d(64, 1, 1))


def build(meshnet_module):
    model = meshnet_module.MeshNet(CONFIG)
    model.head = per_face_head()
    return model


def count(module, skip=()):
    return sum(p.numel() for n, p in module.named_parameters()
               if p.requires_grad and not n.startswith(skip))


def quantised_weights(model, gen):
    """Convs and linears: weights k * 2^-round(log2(sqrt(fan_in))) with k uniform in {-1, 0, 1}
    (std 0.82 / sqrt(fan_in), near PyTorch's default 0.58 / sqrt(fan_in)), biases the same times
    2^-6; BatchNorm gamma 1 + k/16, beta k/16 with k uniform in [-7, 7]; the kernel angles
    alpha = (k + 7) pi / 14 in [0, pi], beta = (k + 7) pi / 7 in [0, 2 pi].
    Three values per weight gzip to 1.2 MB (k in [-7, 7]: 2.8 MB). Small biases keep float32
    accurate: a bias far above a channel's variation over the mesh (Spot's corner vectors are
    ~0.01 long) loses the digits of that variation, and the BatchNorm after it scales the loss up
    (k in [-7, 7] biases at the weights' scale: float32 vs float64 gap 6e-5, these: 1e-5)."""
    nn = torch.nn
    ints = lambda shape, k: torch.randint(-k, k + 1, shape, generator=gen).double()  # noqa: E731
    with torch.no_grad():
        for module in model.modules():
            if isinstance(module, (nn.Conv1d, nn.Conv2d, nn.Linear)):
                fan_in = module.weight[0].numel()
                scale = 2.0 ** -round(math.log2(math.sqrt(fan_in)))
                module.weight.copy_(ints(module.weight.shape, 1) * scale)
                module.bias.copy_(ints(module.bias.shape, 1) * scale / 64)
            elif isinstance(module, (nn.BatchNorm1d, nn.BatchNorm2d)):
                module.weight.copy_(1 + ints(module.weight.shape, 7) / 16)
                module.bias.copy_(ints(module.bias.shape, 7) / 16)
        fkc = model.structural_descriptor.FKC
        fkc.weight_alpha.copy_((ints(fkc.weight_alpha.shape, 7) + 7) * math.pi / 14)
        fkc.weight_beta.copy_((ints(fkc.weight_beta.shape, 7) + 7) * math.pi / 7)


def pow2_round(v, bits=3):
    """v > 0 rounded to `bits` mantissa bits."""
    e = torch.floor(torch.log2(v))
    step = torch.pow(2.0, e - bits)
    return torch.round(v / step) * step


class Runner:
    """The reference forward in eval mode, then texsal's head on concat_mlp's per-face output."""

    def __init__(self, model):
        self.model = model
        self.feature = None
        model.concat_mlp.register_forward_hook(self._keep)

    def _keep(self, module, inputs, output):
        self.feature = output

    def __call__(self, x):
        self.model.eval()
        with torch.no_grad():
            self.model(*x)  # the classifier's output is not used
            return self.model.head(self.feature)[0, 0]


def randomised_running_stats(model, runner, x, gen):
    """Sets each BatchNorm's running statistics, in forward order, from the input it sees in eval
    mode (the earlier layers already randomised): mean + k/8 std (k in [-7, 7]) and var * 2^u
    (u in {-1, -1/2, 0, 1/2, 1}), rounded to a few mantissa bits."""

    def pre_hook(module, inputs):
        h = inputs[0].detach()
        flat = h.transpose(0, 1).reshape(h.size(1), -1)  # [C, B*N(*3)]
        mean, var = flat.mean(1), flat.var(1, unbiased=False).clamp_min(1e-4)
        k = torch.randint(-7, 8, mean.shape, generator=gen).to(h.dtype)
        u = torch.randint(-2, 3, mean.shape, generator=gen).to(h.dtype) / 2
        std = var.sqrt()
        step = torch.pow(2.0, torch.floor(torch.log2(std)) - 4)
        module.running_mean.copy_(torch.round((mean + k / 8 * std) / step) * step)
        module.running_var.copy_(pow2_round(var * torch.pow(2.0, u)))

    handles = [m.register_forward_pre_hook(pre_hook) for m in model.modules()
               if isinstance(m, (torch.nn.BatchNorm1d, torch.nn.BatchNorm2d))]
    runner(x)
    for h in handles:
        h.remove()


def inputs(dtype):
    spot = os.path.join(DATA, "reference", "spot", "inputs")
    arr = lambda n: load_npy_gz(os.path.join(spot, n + ".npy.gz"))  # noqa: E731
    chan = lambda a: torch.from_numpy(a.astype(np.float32).T.copy()).unsqueeze(0).to(dtype)  # noqa
    centers, corners, normals = chan(arr("centers")), chan(arr("corners")), chan(arr("normals"))
    neighbors = torch.from_numpy(arr("neighbors").astype(np.int64)).unsqueeze(0)
    return centers, corners, normals, neighbors


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("reference", help="checkout of " + REFERENCE_REPO)
    ap.add_argument("--seed", type=int, default=5)
    ap.add_argument("--out", default=os.path.join(DATA, "models", "meshnet"))
    args = ap.parse_args()

    sys.path.insert(0, args.reference)
    import models as reference  # noqa: E402  (the reference code: models/__init__.py)
    try:
        commit = subprocess.run(["git", "-C", args.reference, "rev-parse", "HEAD"],
                                capture_output=True, text=True, check=True).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        commit = "unknown"

    torch.manual_seed(args.seed)
    gen = torch.Generator().manual_seed(args.seed)
    model = build(reference)
    backbone = count(model, skip=("classifier.", "head."))
    head = count(model.head)
    print("reference backbone trainable parameters %d, head %d, total %d"
          % (backbone, head, backbone + head))
    assert backbone == BACKBONE_PARAMS and head == HEAD_PARAMS, (backbone, head)

    x = inputs(torch.float32)
    quantised_weights(model, gen)
    randomised_running_stats(model, Runner(model), x, gen)
    state = collections.OrderedDict(
        (k, v) for k, v in model.state_dict().items() if not k.startswith("classifier."))

    os.makedirs(args.out, exist_ok=True)
    with tempfile.TemporaryDirectory() as tmp:
        raw = os.path.join(tmp, "weights.pt")
        torch.save(state, raw)
        raw_bytes = os.path.getsize(raw)
        with open(os.path.join(args.out, "weights.pt.gz"), "wb") as f:
            subprocess.run(["gzip", "-9", "-n", "-c", raw], stdout=f, check=True)
        loaded = build(reference)
        missing, unexpected = loaded.load_state_dict(torch.load(raw), strict=False)
        assert not unexpected and all(k.startswith("classifier.") for k in missing), missing
    gz_bytes = os.path.getsize(os.path.join(args.out, "weights.pt.gz"))

    out32 = Runner(loaded)(x).double()
    loaded64 = copy.deepcopy(loaded).double()
    out64 = Runner(loaded64)(inputs(torch.float64))
    gap = float((out32 - out64).abs().max())
    values = out64.numpy()
    with open(os.path.join(args.out, "expected.csv"), "w") as f:
        f.writelines("%.9g\n" % v for v in values)
    info = {
        "model": "meshnet",
        "reference": REFERENCE_REPO,
        "reference_commit": commit,
        "reference_code": "models/MeshNet.py MeshNet(cfg) with config/train_config.yaml's MeshNet "
                          "section; eval mode; the per-face feature is concat_mlp's output",
        "head": "texsal's per-face head 'head' (Conv1d 1024-256, BN, ReLU, Conv1d 256-64, BN, "
                "ReLU, Conv1d 64-1), defined in this script; the classifier keys are dropped",
        "mesh": "meshes/keenan-crane/spot/spot_textured.obj",
        "inputs": "reference/spot/inputs/{centers,corners,normals,neighbors}.npy.gz",
        "faces": int(values.shape[0]),
        "seed": args.seed,
        "weights": "conv weights k * 2^-round(log2(sqrt(fan_in))), k uniform in {-1, 0, 1}, "
                   "biases the same / 64; BatchNorm gamma 1 + k/16, beta k/16 (k in [-7, 7]); "
                   "running mean/var around the layer input's statistics; FKC alpha (k+7) pi/14, "
                   "beta (k+7) pi/7",
        "trainable_parameters": {"backbone": backbone, "head": head, "total": backbone + head},
        "weights_pt_bytes": raw_bytes,
        "weights_pt_gz_bytes": gz_bytes,
        "expected_dtype": "float64",
        "float32_vs_float64_max_abs": gap,
        "output_mean": float(values.mean()),
        "output_std": float(values.std()),
        "output_max_abs": float(np.abs(values).max()),
        "notes": "closed mesh: no neighbour slot holds the face itself (texsal and the reference "
                 "both put the face itself across a boundary edge, which torch.gather accepts)",
    }
    with open(os.path.join(args.out, "info.json"), "w") as f:
        json.dump(info, f, indent=1)
        f.write("\n")
    print("weights.pt %d bytes, weights.pt.gz %d bytes; float32 vs float64 max abs %.3g; "
          "output mean %.4f std %.4f max abs %.4f"
          % (raw_bytes, gz_bytes, gap, values.mean(), values.std(), np.abs(values).max()))


if __name__ == "__main__":
    main()
