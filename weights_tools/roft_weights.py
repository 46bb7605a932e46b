"""Key layouts of RAFT checkpoints and their mapping to roft's canonical naming, plus a minimal
safetensors writer/reader (the format is simple enough that no extra package is needed).

Canonical naming (what the C++ loader in include/roft/raft/weights.hpp expects) is the
princeton-vl/RAFT naming without the DataParallel prefix `module.`, with
  * each batch norm that follows a strided block's 1x1 projection stored once, as
    `...downsample.1.*` (princeton-vl saves the same module twice, also as `norm3`/`norm4`);
  * `num_batches_tracked` dropped (a training counter, not used in inference).

Layouts accepted:
  * princeton-vl: `module.fnet.conv1.weight`, `module.update_block.gru.convz.weight`, ...
    (with or without the `module.` prefix);
  * torchvision:  `feature_encoder.convnormrelu.0.weight`,
    `update_block.recurrent_block.convgru1.convz.weight`, `mask_predictor.conv.weight`, ...
Architectures: raft-small (SmallEncoder, ConvGRU, bilinear upsampling) and raft-large
(BasicEncoder, SepConvGRU, convex upsampling), told apart by the first conv's width (32 vs 64).
"""
import collections
import json
import re
import struct

import numpy as np


class ConversionError(Exception):
    pass


def detect_layout(keys):
    keys = list(keys)
    if any(k.startswith("feature_encoder.") for k in keys):
        return "torchvision"
    if any(k.startswith("module.fnet.") or k.startswith("fnet.") for k in keys):
        return "princeton-vl"
    raise ConversionError("unknown key layout: expected 'module.fnet.*' (princeton-vl) or "
                          "'feature_encoder.*' (torchvision) keys, got e.g. %r" % keys[:3])


def detect_architecture(canonical):
    w = canonical.get("fnet.conv1.weight")
    if w is None:
        raise ConversionError("no tensor 'fnet.conv1.weight' after key mapping")
    if w.shape[0] == 32:
        return "raft-small"
    if w.shape[0] == 64:
        return "raft-large"
    raise ConversionError("fnet.conv1.weight has %d output channels: expected 32 (small) or 64 (large)"
                          % w.shape[0])


_TV_RULES = [
    (r"^feature_encoder\.", "fnet."),
    (r"^context_encoder\.", "cnet."),
    (r"^(fnet|cnet)\.convnormrelu\.0\.", r"\1.conv1."),
    (r"^(fnet|cnet)\.convnormrelu\.1\.", r"\1.norm1."),
    (r"^(fnet|cnet)\.conv\.", r"\1.conv2."),
    (r"\.convnormrelu(\d)\.0\.", r".conv\1."),
    (r"\.convnormrelu(\d)\.1\.", r".norm\1."),
    (r"^update_block\.motion_encoder\.convcorr(\d)\.0\.", r"update_block.encoder.convc\1."),
    (r"^update_block\.motion_encoder\.convflow(\d)\.0\.", r"update_block.encoder.convf\1."),
    (r"^update_block\.motion_encoder\.conv\.0\.", "update_block.encoder.conv."),
    (r"^mask_predictor\.convrelu\.0\.", "update_block.mask.0."),
    (r"^mask_predictor\.conv\.", "update_block.mask.2."),
]


def torchvision_to_canonical_name(name, arch):
    out = name
    for pat, rep in _TV_RULES:
        out = re.sub(pat, rep, out)
    m = re.match(r"^update_block\.recurrent_block\.convgru(\d)\.conv([zrq])\.(weight|bias)$", out)
    if m:
        k, g, p = m.groups()
        if arch == "raft-small":
            if k != "1":
                raise ConversionError("raft-small has one ConvGRU, found %r" % name)
            out = "update_block.gru.conv%s.%s" % (g, p)
        else:
            out = "update_block.gru.conv%s%s.%s" % (g, k, p)
    return out


def to_canonical(state_dict):
    """Maps a state dict of either layout to (architecture, layout, OrderedDict of float32 arrays)."""
    layout = detect_layout(state_dict.keys())
    arrays = collections.OrderedDict()
    for k, v in state_dict.items():
        arrays[k] = v.detach().cpu().numpy() if hasattr(v, "detach") else np.asarray(v)
    if layout == "princeton-vl":
        stripped = collections.OrderedDict((k[len("module."):] if k.startswith("module.") else k, v)
                                           for k, v in arrays.items())
        arch = detect_architecture(stripped)
        canonical = collections.OrderedDict()
        for k, v in stripped.items():
            if k.endswith("num_batches_tracked"):
                continue
            m = re.match(r"^(.*)\.norm([34])\.(weight|bias|running_mean|running_var)$", k)
            if m:
                twin = "%s.downsample.1.%s" % (m.group(1), m.group(3))
                if twin in stripped:
                    if not np.array_equal(stripped[twin], v):
                        raise ConversionError("%s differs from its twin %s" % (k, twin))
                    continue
            canonical[k] = v
    else:
        probe = {torchvision_to_canonical_name(k, "raft-small"): v for k, v in arrays.items()
                 if k.startswith("feature_encoder.convnormrelu.0.")}
        arch = detect_architecture(probe)
        canonical = collections.OrderedDict()
        for k, v in arrays.items():
            if k.endswith("num_batches_tracked"):
                continue
            canonical[torchvision_to_canonical_name(k, arch)] = v
    for k, v in canonical.items():
        if v.dtype != np.float32:
            raise ConversionError("tensor %r has dtype %s, expected float32" % (k, v.dtype))
    return arch, layout, canonical


def canonical_to_princeton_name(name):
    return "module." + name


# --- safetensors ------------------------------------------------------------------------------

def write_safetensors(path, tensors, metadata=None):
    """tensors: ordered mapping name -> float32 ndarray; metadata: dict of str -> str."""
    header = collections.OrderedDict()
    if metadata:
        header["__metadata__"] = {str(k): str(v) for k, v in metadata.items()}
    offset = 0
    blobs = []
    for name, arr in tensors.items():
        a = np.ascontiguousarray(arr, dtype="<f4")
        b = a.tobytes()
        header[name] = {"dtype": "F32", "shape": list(a.shape), "data_offsets": [offset, offset + len(b)]}
        offset += len(b)
        blobs.append(b)
    h = json.dumps(header, separators=(",", ":")).encode("utf-8")
    h += b" " * ((8 - (8 + len(h)) % 8) % 8)
    with open(path, "wb") as f:
        f.write(struct.pack("<Q", len(h)))
        f.write(h)
        for b in blobs:
            f.write(b)


def read_safetensors(path):
    with open(path, "rb") as f:
        data = f.read()
    (n,) = struct.unpack("<Q", data[:8])
    header = json.loads(data[8:8 + n])
    meta = header.pop("__metadata__", {})
    out = collections.OrderedDict()
    for name, e in sorted(header.items(), key=lambda kv: kv[1]["data_offsets"][0]):
        if e["dtype"] != "F32":
            raise ConversionError("%s: tensor %r has dtype %s, expected F32" % (path, name, e["dtype"]))
        b, en = e["data_offsets"]
        out[name] = np.frombuffer(data[8 + n + b:8 + n + en], dtype="<f4").reshape(e["shape"]).copy()
    return out, meta
