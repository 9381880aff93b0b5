"""Dense weights per network in a traco-sumo checkpoint (format 2), read without libtorch.

usage: python3 tools/ckpt_weights.py CKPT...
A dense layer's weight count is its multiply-adds per row, so the totals compare the
arithmetic per agent-step of two learners' forward passes.
"""
import io, pickle, struct, sys, zipfile
from collections import defaultdict


class Stub:
    """Any pickled class: keeps only the state (the checkpoint's name -> tensor dict)."""

    def __init__(self, *_args, **_kwargs):
        self.state = {}

    def __setstate__(self, state):
        self.state = state

class Unpickler(pickle.Unpickler):
    def find_class(self, module, name):
        if name == "_rebuild_tensor_v2":
            return lambda storage, offset, size, stride, *rest: ("tensor", tuple(size))
        return Stub

    def persistent_load(self, pid):
        return pid


def shapes(path):
    data = open(path, "rb").read()
    if data[:16] != b"TRACO-SUMO-CKPT2":
        sys.exit(f"{path}: not a traco-sumo checkpoint of format 2 (magic TRACO-SUMO-CKPT2)")
    meta_len = struct.unpack("<Q", data[24:32])[0]
    start = 32 + meta_len
    z = zipfile.ZipFile(io.BytesIO(data[start:]))
    pkl = next((n for n in z.namelist() if n.endswith("data.pkl")), None)
    if pkl is None:
        sys.exit(f"{path}: its tensor archive has no data.pkl")
    obj = Unpickler(io.BytesIO(z.read(pkl))).load()
    items = (obj if isinstance(obj, dict) else obj.state).items()
    out = {}
    for name, t in items:
        if isinstance(t, tuple) and t and t[0] == "tensor":
            out[name] = t[1]
    return out


for path in sys.argv[1:]:
    per = defaultdict(int)
    for name, size in shapes(path).items():
        parts = name.replace("|", ".").split(".")
        if parts[0] != "var" or len(size) != 2:
            continue
        parts = parts[1:]
        depth = 2 if parts[0] == "coordinator" else 1
        per[".".join(parts[:depth])] += size[0] * size[1]
    total = sum(per.values())
    print(path)
    for k in sorted(per):
        print(f"  {k:24s} {per[k]:8d}")
    print(f"  {'total':24s} {total:8d}")
