#!/usr/bin/python3
"""Converts a RAFT PyTorch checkpoint (.pth, legacy or zip format; princeton-vl or torchvision key
layout; RAFT-small or RAFT-large) to roft's safetensors file with canonical tensor names.

    /usr/bin/python3 weights_tools/convert_checkpoint.py IN.pth OUT.safetensors

Needs Debian's python3-torch (run with /usr/bin/python3). Prints the architecture, the layout,
the tensor count and the parameter count; exits 1 with a message on a bad checkpoint.
"""
import argparse
import hashlib
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import roft_weights  # noqa: E402


def sha256(path):
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for chunk in iter(lambda: f.read(1 << 20), b""):
            h.update(chunk)
    return h.hexdigest()


def convert(src, dst):
    import torch
    sd = torch.load(src, map_location="cpu")
    if isinstance(sd, dict) and "state_dict" in sd and not any(k.endswith(".weight") for k in sd):
        sd = sd["state_dict"]
    if not isinstance(sd, dict):
        raise roft_weights.ConversionError("%s: expected a state dict, got %s" % (src, type(sd).__name__))
    arch, layout, canonical = roft_weights.to_canonical(sd)
    meta = {
        "format": "roft-raft-weights-1",
        "architecture": arch,
        "source_layout": layout,
        "source_file": os.path.basename(src),
        "source_sha256": sha256(src),
    }
    roft_weights.write_safetensors(dst, canonical, meta)
    nparams = sum(int(v.size) for v in canonical.values())
    print("%s: %s, %s layout, %d tensors, %d parameters -> %s" % (src, arch, layout, len(canonical), nparams, dst))
    return arch


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("input")
    ap.add_argument("output")
    a = ap.parse_args()
    try:
        convert(a.input, a.output)
    except Exception as e:  # torch.load raises many types (pickle, zip, OS); report them all
        print("convert_checkpoint: %s: %s" % (a.input, e), file=sys.stderr)
        sys.exit(1)


if __name__ == "__main__":
    main()
