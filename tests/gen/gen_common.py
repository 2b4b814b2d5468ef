"""Helpers the vector generators share (gen_meshnet.py, gen_pointnet.py): reading the corpus's
gzip-compressed .npy inputs and rounding values to a few mantissa bits."""
import gzip
import io

import numpy as np
import torch


def load_npy_gz(path):
    with gzip.open(path, "rb") as f:
        return np.load(io.BytesIO(f.read()))


def pow2_round(v, bits=3):
    """v > 0 rounded to `bits` mantissa bits."""
    e = torch.floor(torch.log2(v))
    step = torch.pow(2.0, e - bits)
    return torch.round(v / step) * step
