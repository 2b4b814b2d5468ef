#!/usr/bin/python3
"""Weight-compatibility vectors of texsal's PointNet++ models (pointnet2-ssg, pointnet2-msg, sal3d).

Builds the reference implementation from a checkout of its repository, gives it seeded
compressible random weights and randomised BatchNorm running statistics, runs it in eval mode on
texsal's own inputs of a corpus mesh and writes, under OUT (tests/data/models/<model>/):

  weights.pt.gz  torch.save(model.state_dict()) of the float32 reference model, gzip -9 -n
  expected.csv   the reference's eval-mode output in float64, one %.9g value per face, face order
  info.json      seed, mesh, reference repository + commit, float32/float64 gap, margins, notes

References (fetch them; they are never committed to texsal):
  pointnet2-ssg, pointnet2-msg: github.com/yanx27/Pointnet_Pointnet2_pytorch
      models/pointnet2_sem_seg.py, models/pointnet2_sem_seg_msg.py, models/pointnet2_utils.py
  sal3d: github.com/FandosA/3D_Mesh_Saliency_Prediction_PyTorch model/pointnet_pp.py

Inputs: the face centres and unit normals texsal computes, written by its own CLI:
  build/texsal prepare tests/data/meshes/keenan-crane/spot/spot_textured.obj -o /tmp/spot_in

Run (Debian's python3-torch 1.13):
  git clone https://github.com/yanx27/Pointnet_Pointnet2_pytorch /tmp/yanx27
  /usr/bin/python3 tests/gen/gen_pointnet2.py --model pointnet2-ssg --reference /tmp/yanx27 \\
      --inputs /tmp/spot_in --mesh meshes/keenan-crane/spot/spot_textured.obj \\
      --out tests/data/models/pointnet2-ssg
  (likewise pointnet2-msg; sal3d with --reference a clone of FandosA's repository)

What is fixed so that the reference and texsal make the same choices:
  - farthest-point sampling starts at index 0 (the references draw it with torch.randint: the
    reference's own sampling function runs with torch.randint answering 0);
  - eval mode (no dropout; BatchNorm uses the running statistics);
  - yanx27's models hard-code 9 input channels: sa1 is rebuilt with the reference's own class for
    C = 6 ([xyz, normal]); their output is conv2's (log_softmax over one class is always 0);
  - sal3d only: the reference's distance helper (model/common.py get_dists) expands
    |a|^2 + |b|^2 - 2 a.b and replaces negative results by 1e-7 before the square root, so a
    point's distance to itself (every sampled centre is also a point of the finer level) comes out
    as 0, float noise or sqrt(1e-7) = 3.2e-4 depending on rounding, and the inverse-distance
    weights 1/(d + 1e-8) of its other neighbours vary with it. The generator computes the same
    Euclidean distances directly (sqrt(sum (a - b)^2)), exact for coincident points, as texsal
    does; info.json reports the output gap this makes against the unchanged helper.
Every sampling, grouping and interpolation decision is recomputed twice, exactly (float64; it
must equal the reference's float64 run) and as texsal computes it (float32 squared distances,
ties to the lower index); a mesh where the two differ anywhere is refused. With thousands of
decisions some lie within 1e-7 (relative) of their boundary on any mesh of a few thousand faces,
so a margin rule cannot be met; info.json reports the smallest margins.
"""

import argparse
import gzip
import importlib
import io
import json
import math
import os
import subprocess
import sys

import numpy as np
import torch

SPECS = {
    # levels: (points, [radii], [samples]); points 0 = group all
    "pointnet2-ssg": dict(levels=[(1024, [0.1], [32]), (256, [0.2], [32]), (64, [0.4], [32]),
                                  (16, [0.8], [32])], squared=True, repo="yanx27"),
    "pointnet2-msg": dict(levels=[(1024, [0.05, 0.1], [16, 32]), (256, [0.1, 0.2], [16, 32]),
                                  (64, [0.2, 0.4], [16, 32]), (16, [0.4, 0.8], [16, 32])],
                          squared=True, repo="yanx27"),
    "sal3d": dict(levels=[(512, [0.2], [64]), (128, [0.4], [64]), (0, [], [])], squared=False,
                  repo="FandosA"),
}


# ------------------------------------------------------------------------------------------------
# Reference models


def zero_start(fps):
    """The reference's FPS with torch.randint answering 0 (the start index texsal uses)."""

    def wrapped(*args, **kwargs):
        original = torch.randint

        def zeros(*a, **k):
            size = k.get("size", a[2] if len(a) > 2 else None)
            return torch.zeros(size, dtype=k.get("dtype", torch.long))

        torch.randint = zeros
        try:
            return fps(*args, **kwargs)
        finally:
            torch.randint = original

    return wrapped


class Recorder:
    """Collects the sampling and grouping indices the reference computes."""

    def __init__(self):
        self.fps, self.groups = [], []

    def wrap_fps(self, fn):
        def wrapped(*a, **k):
            out = fn(*a, **k)
            self.fps.append(out[0].cpu().numpy().copy())
            return out

        return wrapped

    def wrap_group(self, fn):
        def wrapped(*a, **k):
            out = fn(*a, **k)
            self.groups.append(out[0].cpu().numpy().copy())
            return out

        return wrapped


def direct_dists(points1, points2):
    """Euclidean distances [B,M,N] from the coordinate differences (see the module docstring)."""
    return torch.sqrt(((points1[:, :, None, :] - points2[:, None, :, :]) ** 2).sum(-1))


def build_reference(model_name, root, recorder, patch_distances=True):
    """The reference model for C = 6, its forward as f(xyz [1,N,3], normals [1,N,3]) -> [N]."""
    sys.path.insert(0, root)
    if SPECS[model_name]["repo"] == "yanx27":
        utils = importlib.import_module("models.pointnet2_utils")
        utils.farthest_point_sample = recorder.wrap_fps(zero_start(utils.farthest_point_sample))
        utils.query_ball_point = recorder.wrap_group(utils.query_ball_point)
        if model_name == "pointnet2-ssg":
            net = importlib.import_module("models.pointnet2_sem_seg").get_model(1)
            net.sa1 = utils.PointNetSetAbstraction(1024, 0.1, 32, 6 + 3, [32, 32, 64], False)
        else:
            net = importlib.import_module("models.pointnet2_sem_seg_msg").get_model(1)
            net.sa1 = utils.PointNetSetAbstractionMsg(1024, [0.05, 0.1], [16, 32], 6,
                                                      [[16, 16, 32], [32, 32, 64]])
        captured = {}
        net.conv2.register_forward_hook(lambda m, i, o: captured.__setitem__("out", o))

        def run(xyz, normals):
            net(torch.cat([xyz, normals], 2).permute(0, 2, 1))
            return captured["out"][0, 0]

        return net, run

    sampling = importlib.import_module("model.sampling")
    grouping = importlib.import_module("model.grouping")
    set_abstraction = importlib.import_module("model.set_abstraction")
    propagation = importlib.import_module("model.feature_propagation")
    if patch_distances:
        for module in (sampling, grouping, propagation):
            module.get_dists = direct_dists
    set_abstraction.fps = recorder.wrap_fps(zero_start(sampling.fps))
    set_abstraction.ball_query = recorder.wrap_group(grouping.ball_query)
    net = importlib.import_module("model.pointnet_pp").PointNet_pp(6, 1, False)

    def run(xyz, normals):
        return net(xyz, normals)[0, 0]

    return net, run


# ------------------------------------------------------------------------------------------------
# Compressible random weights and BatchNorm statistics


def pow2(x):
    return 2.0 ** round(math.log2(x))


def randomise(net, rng):
    """Conv weights and biases k * s (k integer in [-7, 7], s a power of two near the default
    init's scale), BatchNorm affine 1 + k/16 and k/16."""
    with torch.no_grad():
        for name, module in net.named_modules():
            if isinstance(module, (torch.nn.Conv1d, torch.nn.Conv2d)):
                fan_in = module.weight[0].numel()
                s = pow2(1.0 / math.sqrt(fan_in)) / 8
                k = rng.integers(-7, 8, size=module.weight.shape)
                module.weight.copy_(torch.from_numpy(k * s))
                if module.bias is not None:
                    module.bias.copy_(torch.from_numpy(rng.integers(-7, 8, module.bias.shape) * s))
            elif isinstance(module, (torch.nn.BatchNorm1d, torch.nn.BatchNorm2d)):
                n = module.num_features
                module.weight.copy_(torch.from_numpy(1 + rng.integers(-7, 8, n) / 16))
                module.bias.copy_(torch.from_numpy(rng.integers(-7, 8, n) / 16))


def calibrate_batchnorm(net, run, xyz, normals, rng):
    """Running statistics near those of each BatchNorm's own eval-mode input, randomised and
    rounded to a few mantissa bits: during one eval-mode forward, a hook on each BatchNorm (in
    forward order, so after the earlier ones are set) measures its input, then sets the variance
    to a power of two near it times (1 + k/16), k in [-4, 4], and the mean to the measured one
    rounded to 1/8 of a power of two near the standard deviation, moved by k/8 of it, k in
    [-2, 2]. Eval-mode activations then stay near unit scale through the whole network."""

    def set_stats(m, inputs):
        x = inputs[0].double()
        dims = [d for d in range(x.dim()) if d != 1]
        mean = x.mean(dims).numpy()
        var = x.var(dims, unbiased=False).numpy()
        n = len(mean)
        var_q = np.array([pow2(max(v, 1e-6)) for v in var]) * (1 + rng.integers(-4, 5, n) / 16)
        unit = np.array([pow2(v) for v in np.sqrt(var_q)])
        mean_q = np.round(mean / (unit / 8)) * (unit / 8) + rng.integers(-2, 3, n) / 8 * unit
        with torch.no_grad():
            m.running_var.copy_(torch.from_numpy(var_q))
            m.running_mean.copy_(torch.from_numpy(mean_q))

    net.eval()
    hooks = [m.register_forward_pre_hook(set_stats) for m in net.modules()
             if isinstance(m, (torch.nn.BatchNorm1d, torch.nn.BatchNorm2d))]
    with torch.no_grad():
        run(xyz, normals)
    for h in hooks:
        h.remove()


# ------------------------------------------------------------------------------------------------
# Decisions: exact (float64), and texsal's (texsal/geometry/point_ops.cpp computes every squared
# distance in float32 as dx*dx + dy*dy + dz*dz, in that order, and breaks ties by the lower
# index; numpy's float32 arithmetic gives the same bits).


def squared_distances(points, p):
    d = points - p
    return d[:, 0] * d[:, 0] + d[:, 1] * d[:, 1] + d[:, 2] * d[:, 2]


def fps(points, count):
    """Indices (ties to the lowest index), the smallest relative gap between the farthest point
    and the next over the steps without an exact tie, and the number of exact ties."""
    chosen = np.zeros(count, dtype=np.int64)
    dist = np.full(len(points), np.inf, dtype=points.dtype)
    margin, ties, far = np.inf, 0, 0
    for i in range(count):
        chosen[i] = far
        dist = np.minimum(dist, squared_distances(points, points[far]))
        if i + 1 < count:
            far = int(np.argmax(dist))
            top2 = np.partition(dist, len(dist) - 2)[-2:]
            gap = float(top2[1]) - float(top2[0])
            if gap == 0:
                ties += 1
            else:
                margin = min(margin, gap / float(top2[1]))
    return chosen, margin, ties


def ball_query(points, queries, r2, samples):
    """Groups, and the smallest relative gap |d^2 - r^2| / r^2 over the points that decide them
    (every point up to the last one taken)."""
    groups = np.zeros((len(queries), samples), dtype=np.int64)
    margin = np.inf
    for q, c in enumerate(queries):
        d2 = squared_distances(points, c)
        inside = np.nonzero(d2 <= r2)[0]
        take = inside[:samples]
        last = take[-1] if len(inside) >= samples else len(points) - 1
        margin = min(margin, float(np.abs(d2[: last + 1].astype(np.float64) - r2).min()) / r2)
        groups[q, : len(take)] = take
        groups[q, len(take):] = take[0]
    return groups, margin


def three_nn(known, unknown):
    """The 3 nearest as sorted index triples, the smallest relative gap between the third and the
    fourth nearest, and the number of exact ties there."""
    margin, ties = np.inf, 0
    index = np.zeros((len(unknown), 3), dtype=np.int64)
    for u, p in enumerate(unknown):
        d2 = squared_distances(known, p)
        order = np.lexsort((np.arange(len(known)), d2))[:4]
        gap = float(d2[order[3]]) - float(d2[order[2]])
        if gap == 0:
            ties += 1
        else:
            margin = min(margin, gap / float(d2[order[3]]))
        index[u] = np.sort(order[:3])
    return index, margin, ties


def decisions(spec, centers, texsal):
    """FPS indices and groups per level (in the order the reference computes them), the 3-NN
    triples per feature-propagation level, and the margins. texsal: float32 as texsal computes
    them (radius^2 in float32); else float64 with the reference's radius ** 2."""
    dt = np.float32 if texsal else np.float64
    xyz = [centers.astype(dt)]
    out = dict(fps=[], groups=[], nn=[])
    margins = dict(fps=np.inf, fps_ties=0, ball=np.inf, three_nn=np.inf, three_nn_ties=0)
    for points, radii, samples in spec["levels"]:
        if points == 0:
            xyz.append(np.zeros((1, 3), dtype=dt))
            continue
        chosen, m, ties = fps(xyz[-1], points)
        margins["fps"] = min(margins["fps"], m)
        margins["fps_ties"] += ties
        out["fps"].append(chosen)
        queries = xyz[-1][chosen]
        for r, k in zip(radii, samples):
            r2 = float(np.float32(r) * np.float32(r)) if texsal else r ** 2
            g, m = ball_query(xyz[-1], queries, dt(r2), k)
            margins["ball"] = min(margins["ball"], m)
            out["groups"].append(g)
        xyz.append(queries)
    for level, (points, _, _) in enumerate(spec["levels"]):
        if points == 0:
            continue
        idx, m, ties = three_nn(xyz[level + 1], xyz[level])
        margins["three_nn"] = min(margins["three_nn"], m)
        margins["three_nn_ties"] += ties
        out["nn"].append(idx)
    return out, margins


def same(a, b):
    return len(a) == len(b) and all(np.array_equal(x, y) for x, y in zip(a, b))


# ------------------------------------------------------------------------------------------------


def git_commit(root):
    try:
        return subprocess.check_output(["git", "-C", root, "rev-parse", "HEAD"], text=True).strip()
    except Exception:
        return None


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--model", required=True, choices=sorted(SPECS))
    ap.add_argument("--reference", required=True, help="checkout of the reference repository")
    ap.add_argument("--commit", help="the checkout's commit (default: git rev-parse HEAD)")
    ap.add_argument("--inputs", required=True, help="`texsal prepare` output (centers.npy, ...)")
    ap.add_argument("--mesh", required=True, help="the mesh, relative to tests/data")
    ap.add_argument("--out", required=True)
    ap.add_argument("--seed", type=int, default=7)
    args = ap.parse_args()
    spec = SPECS[args.model]
    torch.manual_seed(args.seed)
    rng = np.random.default_rng(args.seed)

    centers = np.load(os.path.join(args.inputs, "centers.npy")).astype(np.float32)
    normals = np.load(os.path.join(args.inputs, "normals.npy")).astype(np.float32)
    xyz32 = torch.from_numpy(centers)[None]
    nrm32 = torch.from_numpy(normals)[None]

    rec = Recorder()
    net, run = build_reference(args.model, os.path.abspath(args.reference), rec)
    params = sum(p.numel() for p in net.parameters() if p.requires_grad)
    randomise(net, rng)
    calibrate_batchnorm(net, run, xyz32, nrm32, rng)
    if args.model == "sal3d":
        # Its output ReLU: a conv2 bias that leaves about 4 in 5 faces positive.
        with torch.no_grad():
            net.conv2.bias.zero_()
            pre = []
            hook = net.conv2.register_forward_hook(lambda m, i, o: pre.append(o.detach()))
            run(xyz32, nrm32)
            hook.remove()
            q = float(np.quantile(pre[0].numpy().ravel(), 0.2))
            s = pow2(max(abs(q), 1e-3)) / 8
            net.conv2.bias.fill_(-round(q / s) * s)

    # float32 run (the decisions are recorded here) and float64 run (the expected values).
    rec.fps.clear()
    rec.groups.clear()
    with torch.no_grad():
        out32 = run(xyz32, nrm32).double().numpy()
    fps_ref, groups_ref = list(rec.fps), list(rec.groups)
    state = {k: v.clone() for k, v in net.state_dict().items()}

    rec.fps.clear()
    rec.groups.clear()
    net.double()
    original_float = torch.Tensor.float
    if spec["repo"] == "FandosA":
        torch.Tensor.float = lambda self, *a, **k: self  # its cat(...).float() would undo .double()
    torch.set_default_dtype(torch.float64)  # the references' torch.ones(...) buffers
    try:
        with torch.no_grad():
            out64 = run(xyz32.double(), nrm32.double()).numpy()
    finally:
        torch.Tensor.float = original_float
        torch.set_default_dtype(torch.float32)
    net.float()
    fps_ref64, groups_ref64 = list(rec.fps), list(rec.groups)

    # The decisions: the reference's float64 run against an independent float64 recomputation
    # (ties to the lower index); texsal's float32 ones against both; the reference's float32 run
    # for the record.
    exact, margins = decisions(spec, centers, texsal=False)
    ours, _ = decisions(spec, centers, texsal=True)
    assert same(fps_ref64, exact["fps"]), "the reference's sampling differs from float64"
    assert same(groups_ref64, exact["groups"]), "the reference's grouping differs from float64"
    for key in ("fps", "groups", "nn"):
        if not same(ours[key], exact[key]):
            sys.exit(f"texsal's float32 {key} decisions differ from the exact ones on this mesh "
                     "(a decision within float32 rounding of its boundary): pick another mesh")
    if margins["three_nn_ties"]:
        sys.exit("an exact tie between the third and fourth nearest points: pick another mesh")
    same32 = same(fps_ref, exact["fps"]) and same(groups_ref, exact["groups"])

    extra = {}
    if args.model == "sal3d":
        # The unchanged distance helper, for the record.
        for name in list(sys.modules):
            if name == "model" or name.startswith("model."):
                del sys.modules[name]
        rec2 = Recorder()
        net_u, run_u = build_reference(args.model, os.path.abspath(args.reference), rec2,
                                       patch_distances=False)
        net_u.load_state_dict(state)
        net_u.eval()
        with torch.no_grad():
            out_u = run_u(xyz32, nrm32).double().numpy()
        extra["max_abs_gap_unchanged_get_dists_float32"] = float(np.abs(out_u - out64).max())

    os.makedirs(args.out, exist_ok=True)
    buf = io.BytesIO()
    torch.save(state, buf)
    with open(os.path.join(args.out, "weights.pt.gz"), "wb") as f:
        f.write(gzip.compress(buf.getvalue(), compresslevel=9, mtime=0))
    with open(os.path.join(args.out, "expected.csv"), "w") as f:
        f.write("".join("%.9g\n" % v for v in out64))
    info = {
        "model": args.model,
        "mesh": args.mesh,
        "faces": int(len(centers)),
        "seed": args.seed,
        "reference": {
            "yanx27": "github.com/yanx27/Pointnet_Pointnet2_pytorch",
            "FandosA": "github.com/FandosA/3D_Mesh_Saliency_Prediction_PyTorch",
        }[spec["repo"]],
        "reference_commit": args.commit or git_commit(args.reference),
        "trainable_parameters": int(params),
        "weights_pt_bytes": len(buf.getvalue()),
        "max_abs_float32_float64": float(np.abs(out32 - out64).max()),
        "output_mean": float(out64.mean()),
        "output_std": float(out64.std()),
        "output_positive_fraction": float((out64 > 0).mean()),
        "decision_margins": {
            "note": "smallest relative gap of a squared distance to its decision boundary, over "
                    "the decisions that matter; exact ties are broken by the lower index",
            "ball_query_vs_radius": float(margins["ball"]),
            "three_nn_third_vs_fourth": float(margins["three_nn"]),
            "fps_farthest_vs_next": float(margins["fps"]),
            "fps_exact_ties": int(margins["fps_ties"]),
        },
        "float32_reference_same_decisions": bool(same32),
        "notes": "eval mode; farthest-point sampling from index 0; expected.csv is the float64 "
                 "run of the reference" + (
                     "; sa1 rebuilt for 6 input channels; the output is conv2's (log_softmax over "
                     "one class is always 0)" if spec["repo"] == "yanx27" else
                     "; distances computed directly instead of get_dists' expanded, clamped form "
                     "(see tests/gen/gen_pointnet2.py)"),
    }
    info.update(extra)
    with open(os.path.join(args.out, "info.json"), "w") as f:
        json.dump(info, f, indent=1)
        f.write("\n")
    print(json.dumps(info, indent=1))


if __name__ == "__main__":
    main()
