#!/usr/bin/env python3
"""Weight-compatibility vectors of texsal's `meshnet` and `meshnet++` models
(src/texsal/nn/models/meshnet.cpp, meshnet2.cpp).

The references are MeshNet (Feng et al., AAAI 2019) as published in iMoonLab/MeshNet
(models/MeshNet.py, models/layers.py) and MeshNet++ (Singh et al. 2021) as published in
VimsLab/MeshNet2 (models/MeshNet2.py, layers.py, pseduo_layers.py, structural_descriptor.py,
spatial_descriptor.py). Each is read from a checkout given on the command line and is never copied
into texsal:

    git clone https://github.com/iMoonLab/MeshNet /tmp/MeshNet
    git -C /tmp/MeshNet checkout 70f9115a121cef71f62d774088771337c3beaf4b
    /usr/bin/python3 tests/gen/gen_meshnet.py /tmp/MeshNet
    git clone https://github.com/VimsLab/MeshNet2 /tmp/MeshNet2
    git -C /tmp/MeshNet2 checkout 381464838dab44a971125c96cd19d906bb2d21ae
    /usr/bin/python3 tests/gen/gen_meshnet.py --model meshnet++ /tmp/MeshNet2

(Debian 12's python3-torch 1.13 and numpy; gzip on PATH. MeshNet2's models/__init__.py imports
its plotting helpers, sanity_check.py, which import matplotlib; without matplotlib those modules
are stubbed: the forward never calls them.) What it does, for either model:
  - builds the reference with its published configuration (MeshNet: config/train_config.yaml,
    num_kernel 64, sigma 0.2, aggregation 'Concat'; MeshNet++: config/*.yaml, num_kernel 64,
    ConvSurface 'Weighted' with 4 samples per neighbour, blocks [3, 4, 4], and pool_rate 1, as
    texsal uses it) and checks its backbone parameter count;
  - adds texsal's per-face head under the name texsal gives it, `head`: Conv1d 1024->256, BN, ReLU,
    Conv1d 256->64, BN, ReLU, Conv1d 64->1 (indices 0..6), defined here, not in the reference;
  - draws seeded weights that gzip well (k in {-1, 0, 1} times a power of two near the default
    init's range, small biases; MeshNet's kernel angles on a grid of pi/14, MeshNet++'s surface
    directions k/8), randomises every BatchNorm's running statistics around the statistics of the
    layer's input on the mesh (so eval-mode BatchNorm is far from the identity), and saves
    torch.save(state_dict) without the keys texsal does not have (the classifier's; MeshNet++'s
    frozen conv_surface_n.alpha_beta_gamma_nonparam.* sample weights) as weights.pt.gz
    (gzip -9 -n);
  - runs the reference's own forward in eval mode on Spot (5,856 faces, a closed 2-manifold, so
    no neighbour slot holds the face itself): its inputs are tests/data/reference/spot/inputs/
    *.npy.gz, the published preprocessing's inputs that texsal's preprocessing reproduces
    (tests/texture/network_inputs_test.cpp) and that the C++ test feeds as well. A forward hook
    takes the per-face feature [1,1024,F] before the reference's max pool and classifier
    (MeshNet: concat_mlp's output; MeshNet++: mesh_block_3's) and the head maps it to one value per
    face. The outputs are computed in float64 (expected.csv, one %.9g value per face) and in
    float32 (their gap goes to info.json).
MeshNet in eval mode has no random choice (the face mask of its forward is for training only).
MeshNet++ has two, which texsal makes per-mesh preprocessing (prepare_meshnet2): the ring samples
its ConvSurface draws by perimeter at every forward, and the barycentric sample weights it draws at
construction. This script draws both exactly as texsal does (texsal_samples below, the same
splitmix64 streams per ring and face) and hands them to the reference: the resampler returns
texsal's samples, and alpha, beta, gamma hold texsal's weights. The vertices the reference reads
are centre + corner vector of each face (three per face). Apart from ReLU and maxima, continuous
in their input, nothing else is decided.
"""
import argparse
import collections
import copy
import importlib.util
import json
import math
import os
import subprocess
import sys
import tempfile
import types

import numpy as np
import torch

from gen_common import load_npy_gz, pow2_round

HERE = os.path.dirname(os.path.abspath(__file__))
DATA = os.path.normpath(os.path.join(HERE, "..", "data"))
SPOT = os.path.join(DATA, "reference", "spot", "inputs")
MESHNET_CONFIG = {
    "structural_descriptor": {"num_kernel": 64, "sigma": 0.2},
    "mesh_convolution": {"aggregation_method": "Concat"},
    "mask_ratio": 0.95,
    "dropout": 0.5,
    "num_classes": 40,
}
MESHNET2_CONFIG = {
    "num_kernel": 64,
    "ConvSurface": {"num_samples_per_neighbor": 4, "rs_mode": "Weighted", "num_kernel": 64},
    "MeshBlock": {"blocks": [3, 4, 4]},
}
MODELS = {
    "meshnet": {"repo": "iMoonLab/MeshNet", "backbone": 3585919, "out": "meshnet"},
    "meshnet++": {"repo": "VimsLab/MeshNet2", "backbone": 999296, "out": "meshnet/meshnet2"},
}  # backbone: trainable parameters without the classifier; texsal's test asserts them
HEAD_PARAMS = 279553
SURFACES = ("conv_surface_1", "conv_surface_2", "conv_surface_3")



def spot(name):
    return load_npy_gz(os.path.join(SPOT, name + ".npy.gz"))


def channels(a, dtype):
    """[F,C] -> [1,C,F]"""
    return torch.from_numpy(a.astype(np.float32).T.copy()).unsqueeze(0).to(dtype)


def per_face_head(width=1024):
    nn = torch.nn
    return nn.Sequential(nn.Conv1d(width, 256, 1), nn.BatchNorm1d(256), nn.ReLU(),
                         nn.Conv1d(256, 64, 1), nn.BatchNorm1d(64), nn.ReLU(),
                         nn.Conv1d(64, 1, 1))


def count(module, skip=()):
    return sum(p.numel() for n, p in module.named_parameters()
               if p.requires_grad and not n.startswith(skip))


def quantised_weights(model, gen):
    """Convs and linears: weights k * 2^-round(log2(sqrt(fan_in))) with k uniform in {-1, 0, 1}
    (std 0.82 / sqrt(fan_in), near PyTorch's default 0.58 / sqrt(fan_in)), biases the same times
    2^-6; BatchNorm gamma 1 + k/16, beta k/16 with k uniform in [-7, 7]; MeshNet's kernel angles
    alpha = (k + 7) pi / 14 in [0, pi], beta = (k + 7) pi / 7 in [0, 2 pi]; MeshNet++'s surface
    directions k/8 (no zero column).
    Three values per weight gzip to 1.2 MB for MeshNet (k in [-7, 7]: 2.8 MB). Small biases keep
    float32 accurate: a bias far above a channel's variation over the mesh (Spot's corner vectors
    are ~0.01 long) loses the digits of that variation, and the BatchNorm after it scales the loss
    up (MeshNet with k in [-7, 7] biases at the weights' scale: float32 vs float64 gap 6e-5,
    these: 1e-5)."""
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
        if hasattr(model, "structural_descriptor"):
            fkc = model.structural_descriptor.FKC
            fkc.weight_alpha.copy_((ints(fkc.weight_alpha.shape, 7) + 7) * math.pi / 14)
            fkc.weight_beta.copy_((ints(fkc.weight_beta.shape, 7) + 7) * math.pi / 7)
        for name in SURFACES:
            if hasattr(model, name):
                d = getattr(model, name).directions
                d.copy_(ints(d.shape, 7) / 8)
                assert (d.abs().sum(0) > 0).all(), name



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


class Runner:
    """The reference forward in eval mode, then texsal's head on the per-face feature, the output
    of the module `feature_of` (the reference's classifier output is not used)."""

    def __init__(self, model, feature_of):
        self.model = model
        self.feature = None
        getattr(model, feature_of).register_forward_hook(self._keep)

    def _keep(self, module, inputs, output):
        self.feature = output

    def __call__(self, x):
        self.model.eval()
        with torch.no_grad():
            self.model(*x)
            return self.model.head(self.feature)[0, 0]


# ---- MeshNet ----------------------------------------------------------------------------------

class MeshNetCase:
    feature_of = "concat_mlp"
    dropped = ("classifier.",)
    notes = ("closed mesh: no neighbour slot holds the face itself (texsal and the reference both "
             "put the face itself across a boundary edge, which torch.gather accepts)")
    code = ("models/MeshNet.py MeshNet(cfg) with config/train_config.yaml's MeshNet section; eval "
            "mode; the per-face feature is concat_mlp's output")
    inputs_used = "reference/spot/inputs/{centers,corners,normals,neighbors}.npy.gz"

    def __init__(self, reference_dir):
        sys.path.insert(0, reference_dir)
        import models  # noqa: E402  (the reference code: models/__init__.py)
        self.reference = models
        self.arrays = {n: spot(n) for n in ("centers", "corners", "normals", "neighbors")}

    def build(self):
        model = self.reference.MeshNet(MESHNET_CONFIG)
        model.head = per_face_head()
        return model

    def inputs(self, dtype):
        a = self.arrays
        neighbors = torch.from_numpy(a["neighbors"].astype(np.int64)).unsqueeze(0)
        return (channels(a["centers"], dtype), channels(a["corners"], dtype),
                channels(a["normals"], dtype), neighbors)

    def prepare(self, model):
        return model

    def run64(self, model):
        return Runner(model, self.feature_of)(self.inputs(torch.float64))


# ---- MeshNet++ --------------------------------------------------------------------------------

_MASK = (1 << 64) - 1
_SLOT_SEED = 0x6D6573686E657432  # texsal's kSlotSeed ("meshnet2")
_WEIGHT_SEED = 0x6261727963656E74  # texsal's kWeightSeed ("barycent")


def _splitmix64(seed):
    """texsal's SplitMix64 stream: a function returning uniforms in [0, 1)."""
    state = seed

    def uniform():
        nonlocal state
        state = (state + 0x9E3779B97F4A7C15) & _MASK
        z = state
        z = ((z ^ (z >> 30)) * 0xBF58476D1CE4E5B9) & _MASK
        z = ((z ^ (z >> 27)) * 0x94D049BB133111EB) & _MASK
        return ((z ^ (z >> 31)) >> 11) * 2.0 ** -53

    return uniform


def texsal_samples(corners, ring, r):
    """texsal's samples of ring r (0, 1, 2), prepare_meshnet2 and barycentric_weights: per face,
    3|ring| draws of the ring's slots with probability proportional to the faces' perimeters
    (float64, from the float32 corner vectors), then the ring itself; per sample the barycentric
    weights 1 - sqrt(u1), sqrt(u1)(1 - u2), sqrt(u1) u2 (float32). One splitmix64 stream per
    (ring, face) for the slots, one for the weights. Returns face ids [F,S] and weights [F,S,3].
    `ring` must be in the published preprocessing's order (Spot's published inputs are): texsal
    maps other orders to that one before drawing (published_slot_order in meshnet2.cpp)."""
    nf, w = ring.shape
    s = 4 * w
    c = corners.astype(np.float64).reshape(nf, 3, 3)
    perimeter = np.zeros(nf)
    for a in range(3):
        d = c[:, a] - c[:, (a + 1) % 3]
        perimeter = perimeter + np.sqrt(d[:, 0] * d[:, 0] + d[:, 1] * d[:, 1] + d[:, 2] * d[:, 2])
    ids = np.zeros((nf, s), np.int64)
    weights = np.zeros((nf, s, 3), np.float32)
    for f in range(nf):
        uniform = _splitmix64(_SLOT_SEED ^ (r << 56) ^ f)
        row = ring[f]
        cumulative, total = [], 0.0
        for j in range(w):
            total += perimeter[row[j]]
            cumulative.append(total)
        for q in range(s - w):
            u = uniform()
            if total > 0:
                j = int(np.searchsorted(cumulative, u * total, side="right"))
            else:
                j = int(u * w)
            ids[f, q] = row[min(j, w - 1)]
        ids[f, s - w:] = row
        uniform = _splitmix64(_WEIGHT_SEED ^ (r << 56) ^ f)
        for q in range(s):
            r1 = math.sqrt(uniform())
            r2 = uniform()
            weights[f, q] = (1.0 - r1, r1 * (1.0 - r2), r1 * r2)
    return ids, weights


class FixedResample(torch.nn.Module):
    """Stands for the reference's NeighborResampleWeighted: returns texsal's samples and their
    corners, gathered by the reference's own ConvSurface.get_neighbor_corners."""

    def __init__(self, surface, ids):
        super().__init__()
        self.surface = [surface]  # not a submodule
        self.ids = torch.from_numpy(ids).unsqueeze(0)
        self.mesh = None

    def forward(self, ring_n=None, neighbor_corners=None):
        verts, faces = self.mesh
        return self.ids, self.surface[0].get_neighbor_corners(faces, verts, self.ids)


class _Stub(types.ModuleType):
    def __getattr__(self, name):
        return _Stub(name)


class MeshNet2Case:
    feature_of = "mesh_block_3"
    dropped = ("classifier.",) + tuple(n + ".alpha_beta_gamma_nonparam." for n in SURFACES)
    notes = ("pool_rate 1; the ring samples and barycentric weights are texsal's (the splitmix64 "
             "streams of prepare_meshnet2 and barycentric_weights), handed to the reference's "
             "ConvSurface; its frozen alpha/beta/gamma are not in weights.pt.gz (texsal draws "
             "them per face index, outside the model); vertices = centre + corner vector, three "
             "per face")
    code = ("models/MeshNet2.py MeshNet2(cfg, num_faces=5856, num_cls=2, pool_rate=1) with "
            "config/*.yaml's model section; eval mode; the per-face feature is mesh_block_3's "
            "output")
    inputs_used = "reference/spot/inputs/{centers,corners,normals,ring_1,ring_2,ring_3}.npy.gz"

    def __init__(self, reference_dir):
        if importlib.util.find_spec("matplotlib") is None:
            for n in ("matplotlib", "matplotlib.pyplot", "matplotlib.gridspec", "mpl_toolkits",
                      "mpl_toolkits.axes_grid1", "mpl_toolkits.mplot3d"):
                sys.modules.setdefault(n, _Stub(n))
        sys.path.insert(0, reference_dir)
        import models  # noqa: E402  (the reference code: models/__init__.py)
        self.reference = models
        self.arrays = {n: spot(n) for n in ("centers", "corners", "normals", "ring_1", "ring_2",
                                            "ring_3")}
        self.nf = self.arrays["centers"].shape[0]
        self.samples = [texsal_samples(self.arrays["corners"], self.arrays["ring_%d" % (r + 1)], r)
                        for r in range(3)]

    def build(self):
        model = self.reference.MeshNet2(MESHNET2_CONFIG, self.nf, 2, 1)
        model.head = per_face_head()
        return model

    def prepare(self, model):
        for name, (ids, weights) in zip(SURFACES, self.samples):
            surface = getattr(model, name)
            surface.neighbor_resample = FixedResample(surface, ids)
            abg = surface.alpha_beta_gamma_nonparam
            w = torch.from_numpy(weights).to(abg.alpha.dtype)
            abg.alpha.data, abg.beta.data, abg.gamma.data = (w[:, :, i].clone() for i in range(3))
        return model

    def inputs(self, dtype):
        a = self.arrays
        c = torch.from_numpy(a["centers"].astype(np.float32)).to(dtype)
        k = torch.from_numpy(a["corners"].astype(np.float32)).to(dtype).view(self.nf, 3, 3)
        verts = (c.unsqueeze(1) + k).reshape(1, 3 * self.nf, 3)
        faces = torch.arange(3 * self.nf).view(1, self.nf, 3)
        rings = [torch.from_numpy(a["ring_%d" % r].astype(np.int64)).unsqueeze(0)
                 for r in (1, 2, 3)]
        return (verts, faces, channels(a["centers"], dtype), channels(a["normals"], dtype),
                *rings)

    def run64(self, model):
        x = self.inputs(torch.float64)
        for name in SURFACES:  # the deep copy's resamplers point at the copy's surfaces
            getattr(model, name).neighbor_resample.surface = [getattr(model, name)]
        bind_mesh(model, x)
        saved = torch.get_default_dtype()
        torch.set_default_dtype(torch.float64)  # the reference's placeholders follow it
        try:
            return Runner(model, self.feature_of)(x)
        finally:
            torch.set_default_dtype(saved)


def bind_mesh(model, x):
    """Tells MeshNet++'s fixed resamplers the vertices and faces of the inputs x."""
    for name in SURFACES:
        if hasattr(model, name):
            getattr(model, name).neighbor_resample.mesh = (x[0], x[1])


# ---- main -------------------------------------------------------------------------------------

def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("reference", help="checkout of iMoonLab/MeshNet or VimsLab/MeshNet2")
    ap.add_argument("--model", choices=sorted(MODELS), default="meshnet")
    ap.add_argument("--seed", type=int, default=5)
    ap.add_argument("--out", help="default tests/data/models/meshnet (meshnet++: .../meshnet2)")
    ap.add_argument("--reference-commit", help="when the checkout is not a git work tree")
    args = ap.parse_args()
    spec = MODELS[args.model]
    out_dir = args.out or os.path.join(DATA, "models", spec["out"])
    commit = args.reference_commit
    if not commit:
        try:
            commit = subprocess.run(["git", "-C", args.reference, "rev-parse", "HEAD"],
                                    capture_output=True, text=True, check=True).stdout.strip()
        except (OSError, subprocess.CalledProcessError):
            commit = "unknown"
    case = (MeshNetCase if args.model == "meshnet" else MeshNet2Case)(args.reference)

    torch.manual_seed(args.seed)
    gen = torch.Generator().manual_seed(args.seed)
    model = case.prepare(case.build())
    backbone = count(model, skip=("classifier.", "head."))
    head = count(model.head)
    print("%s: reference backbone trainable parameters %d, head %d, total %d"
          % (args.model, backbone, head, backbone + head))
    assert backbone == spec["backbone"] and head == HEAD_PARAMS, (backbone, head)

    x = case.inputs(torch.float32)
    quantised_weights(model, gen)
    runner = Runner(model, case.feature_of)
    bind_mesh(model, x)
    randomised_running_stats(model, runner, x, gen)
    state = collections.OrderedDict(
        (k, v) for k, v in model.state_dict().items() if not k.startswith(case.dropped))

    os.makedirs(out_dir, exist_ok=True)
    with tempfile.TemporaryDirectory() as tmp:
        raw = os.path.join(tmp, "weights.pt")
        torch.save(state, raw)
        raw_bytes = os.path.getsize(raw)
        with open(os.path.join(out_dir, "weights.pt.gz"), "wb") as f:
            subprocess.run(["gzip", "-9", "-n", "-c", raw], stdout=f, check=True)
        loaded = case.prepare(case.build())
        missing, unexpected = loaded.load_state_dict(torch.load(raw), strict=False)
        assert not unexpected and all(k.startswith(case.dropped) for k in missing), missing
    gz_bytes = os.path.getsize(os.path.join(out_dir, "weights.pt.gz"))

    bind_mesh(loaded, x)
    out32 = Runner(loaded, case.feature_of)(x).double()
    out64 = case.run64(copy.deepcopy(loaded).double())
    gap = float((out32 - out64).abs().max())
    values = out64.numpy()
    with open(os.path.join(out_dir, "expected.csv"), "w") as f:
        f.writelines("%.9g\n" % v for v in values)
    info = {
        "model": args.model,
        "reference": spec["repo"],
        "reference_commit": commit,
        "reference_code": case.code,
        "head": "texsal's per-face head 'head' (Conv1d 1024-256, BN, ReLU, Conv1d 256-64, BN, "
                "ReLU, Conv1d 64-1), defined in this script; the classifier keys are dropped",
        "mesh": "meshes/keenan-crane/spot/spot_textured.obj",
        "inputs": case.inputs_used,
        "faces": int(values.shape[0]),
        "seed": args.seed,
        "weights": "conv weights k * 2^-round(log2(sqrt(fan_in))), k uniform in {-1, 0, 1}, "
                   "biases the same / 64; BatchNorm gamma 1 + k/16, beta k/16 (k in [-7, 7]); "
                   "running mean/var around the layer input's statistics; " +
                   ("FKC alpha (k+7) pi/14, beta (k+7) pi/7" if args.model == "meshnet" else
                    "ConvSurface directions k/8"),
        "trainable_parameters": {"backbone": backbone, "head": head, "total": backbone + head},
        "weights_pt_bytes": raw_bytes,
        "weights_pt_gz_bytes": gz_bytes,
        "expected_dtype": "float64",
        "float32_vs_float64_max_abs": gap,
        "output_mean": float(values.mean()),
        "output_std": float(values.std()),
        "output_max_abs": float(np.abs(values).max()),
        "notes": case.notes,
    }
    with open(os.path.join(out_dir, "info.json"), "w") as f:
        json.dump(info, f, indent=1)
        f.write("\n")
    print("weights.pt %d bytes, weights.pt.gz %d bytes; float32 vs float64 max abs %.3g; "
          "output mean %.4f std %.4f max abs %.4f"
          % (raw_bytes, gz_bytes, gap, values.mean(), values.std(), np.abs(values).max()))


if __name__ == "__main__":
    main()
