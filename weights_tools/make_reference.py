#!/usr/bin/python3
"""Writes PyTorch reference inputs and outputs for roft's RAFT tests (safetensors files).

The reference is torchvision 0.14's RAFT (an implementation independent of roft, which reproduces
princeton-vl/RAFT), loaded with the canonical weights through the inverse of the key mapping in
roft_weights.py. The refinement loop below is torchvision's `RAFT.forward`, written out so that it
can also take a warm-start flow (princeton-vl's `flow_init`); `check_loop` asserts it gives
exactly torchvision's own forward.

    /usr/bin/python3 weights_tools/make_reference.py small --weights weights/raft-small.safetensors \
        --data tests/data --out tests/data/raft
    /usr/bin/python3 weights_tools/make_reference.py large --out build/generated

`small`: the pretrained RAFT-small on Middlebury Urban (640x480, with its end-point error against
the ground truth) and on the real EuRoC V2 pair (752x480), 12 iterations; per-stage references on
a 224x160 crop; a 170x130 crop (padded like RAFT's InputPadder) with a warm start.
`large`: RAFT-large with seeded random weights (conv and batch-norm parameters all random, so
batch-norm folding is exercised), saved as .pth in both key layouts, converted with
convert_checkpoint.py, plus its references at 160x128 (same stages).
"""
import argparse
import collections
import os
import sys

import numpy as np
import torch
import torch.nn.functional as F
from PIL import Image

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import roft_weights  # noqa: E402
import convert_checkpoint  # noqa: E402
from torchvision.models.optical_flow import raft_large, raft_small  # noqa: E402
from torchvision.models.optical_flow._utils import make_coords_grid, upsample_flow  # noqa: E402

ITERS = 12


def build_model(arch, canonical):
    model = raft_small(weights=None) if arch == "raft-small" else raft_large(weights=None)
    sd = model.state_dict()
    new = collections.OrderedDict()
    for k, v in sd.items():
        if k.endswith("num_batches_tracked"):
            new[k] = v
            continue
        c = roft_weights.torchvision_to_canonical_name(k, arch)
        if c not in canonical:
            raise RuntimeError("canonical weights lack %s (torchvision %s)" % (c, k))
        t = torch.from_numpy(np.array(canonical[c]))
        assert tuple(t.shape) == tuple(v.shape), (k, t.shape, v.shape)
        new[k] = t
    model.load_state_dict(new)
    return model.eval()


def load_image(path):
    """HxWx3 uint8 RGB (grayscale replicated) -> 1x3xHxW float in [0, 255]."""
    im = np.array(Image.open(path).convert("RGB"))
    return torch.from_numpy(im).permute(2, 0, 1)[None].float()


def normalize(img):
    return 2 * (img / 255.0) - 1.0


def pad_sintel(img):
    """princeton-vl InputPadder, mode 'sintel': replicate-pad H, W up to multiples of 8, centred."""
    h, w = img.shape[-2:]
    ph = (((h // 8) + 1) * 8 - h) % 8
    pw = (((w // 8) + 1) * 8 - w) % 8
    pad = [pw // 2, pw - pw // 2, ph // 2, ph - ph // 2]
    return F.pad(img, pad, mode="replicate"), pad


@torch.no_grad()
def run(model, img1, img2, iters, flow_init=None):
    """torchvision RAFT.forward on [0,255] images (padded), optionally warm-started; returns a dict."""
    i1, i2 = normalize(img1), normalize(img2)
    n, _, h, w = i1.shape
    fmaps = model.feature_encoder(torch.cat([i1, i2], dim=0))
    fmap1, fmap2 = torch.chunk(fmaps, chunks=2, dim=0)
    model.corr_block.build_pyramid(fmap1, fmap2)
    cnet = model.context_encoder(i1)
    hd = model.update_block.hidden_state_size
    net, inp = torch.split(cnet, [hd, cnet.shape[1] - hd], dim=1)
    net, inp = torch.tanh(net), F.relu(inp)
    coords0 = make_coords_grid(n, h // 8, w // 8)
    coords1 = make_coords_grid(n, h // 8, w // 8)
    if flow_init is not None:
        coords1 = coords1 + flow_init
    out = {"fmap1": fmap1, "fmap2": fmap2, "cnet": cnet}
    for it in range(iters):
        corr = model.corr_block.index_pyramid(centroids_coords=coords1)
        flow = coords1 - coords0
        net_in = net
        net, delta = model.update_block(net, inp, corr, flow)
        if it == 1:  # the second step: its input flow is non-zero, so every input is exercised
            out.update({"step_net_in": net_in, "step_inp": inp, "step_corr": corr, "step_flow": flow,
                        "step_net_out": net, "step_delta": delta})
        coords1 = coords1 + delta
        mask = None if model.mask_predictor is None else model.mask_predictor(net)
        up = upsample_flow(flow=(coords1 - coords0), up_mask=mask)
        if it == 1 and mask is not None:
            out["step_mask"] = mask
    out["flow_low"] = coords1 - coords0
    out["flow_up"] = up
    if mask is not None:
        out["up_mask"] = mask
    return out


@torch.no_grad()
def check_loop(model, img1, img2):
    mine = run(model, img1, img2, 3)["flow_up"]
    theirs = model(normalize(img1), normalize(img2), num_flow_updates=3)[-1]
    assert torch.equal(mine, theirs), "refinement loop differs from torchvision's forward"


@torch.no_grad()
def corr_probe(model, fmap1, fmap2, seed):
    """Correlation lookup at coordinates that include sub-pixel, boundary and far-outside points."""
    model.corr_block.build_pyramid(fmap1, fmap2)
    g = torch.Generator().manual_seed(seed)
    n, _, h, w = fmap1.shape
    coords = make_coords_grid(n, h, w) + 6.0 * torch.randn(n, 2, h, w, generator=g)
    coords[:, :, 0, 0] = torch.tensor([-20.5, 3.25])   # far outside on the left
    coords[:, :, 0, 1] = torch.tensor([w - 1.0, h - 1.0])  # exactly the last pixel
    coords[:, :, 1, 0] = torch.tensor([w + 30.0, -40.0])   # outside every level
    return coords, model.corr_block.index_pyramid(centroids_coords=coords)


@torch.no_grad()
def upsample_probe(model, out):
    flow = out["flow_low"]
    mask = out.get("up_mask")
    return upsample_flow(flow=flow, up_mask=mask)


def stage_refs(model, img1, img2, seed):
    out = run(model, img1, img2, ITERS)
    refs = collections.OrderedDict()
    refs["image1"], refs["image2"] = img1[0], img2[0]
    for k in ["fmap1", "fmap2", "cnet", "step_net_in", "step_inp", "step_corr", "step_flow",
              "step_net_out", "step_delta", "step_mask", "flow_low", "up_mask", "flow_up"]:
        if k in out:
            refs[k] = out[k][0]
    coords, corr = corr_probe(model, out["fmap1"], out["fmap2"], seed)
    refs["corr_coords"], refs["corr_out"] = coords[0], corr[0]
    refs["upsample_out"] = upsample_probe(model, out)[0]
    return refs


def to_numpy(d):
    return collections.OrderedDict((k, v.detach().numpy().astype(np.float32)) for k, v in d.items())


def read_flo(path):
    with open(path, "rb") as f:
        magic = np.fromfile(f, np.float32, 1)[0]
        assert magic == 202021.25, path
        w, h = np.fromfile(f, np.int32, 2)
        return np.fromfile(f, np.float32, 2 * w * h).reshape(h, w, 2)


def epe(flow_up, gt):
    """Mean end-point error over pixels with valid ground truth (|gt| < 1e9, Middlebury's unknown)."""
    f = flow_up[0].permute(1, 2, 0).numpy().astype(np.float64)
    valid = (np.abs(gt[..., 0]) < 1e9) & (np.abs(gt[..., 1]) < 1e9)
    return float(np.linalg.norm(f - gt, axis=-1)[valid].mean())


def warm_start_refs(model, img1, img2):
    """Odd-size crop, padded; 4 cold iterations, then 4 more warm-started from their low-res flow."""
    p1, pad = pad_sintel(img1)
    p2, _ = pad_sintel(img2)
    cold = run(model, p1, p2, 4)
    warm = run(model, p1, p2, 4, flow_init=cold["flow_low"])
    refs = collections.OrderedDict()
    refs["image1"], refs["image2"] = img1[0], img2[0]
    refs["cold_flow_low"] = cold["flow_low"][0]
    h, w = img1.shape[-2:]
    refs["cold_flow_up"] = cold["flow_up"][0][:, pad[2]:pad[2] + h, pad[0]:pad[0] + w]
    refs["warm_flow_low"] = warm["flow_low"][0]
    refs["warm_flow_up"] = warm["flow_up"][0][:, pad[2]:pad[2] + h, pad[0]:pad[0] + w]
    return refs


def make_small(args):
    canonical, meta = roft_weights.read_safetensors(args.weights)
    model = build_model("raft-small", canonical)
    os.makedirs(args.out, exist_ok=True)
    tv = "torch %s, torchvision %s" % (torch.__version__, __import__("torchvision").__version__)
    common = {"generator": "weights_tools/make_reference.py", "reference": "torchvision RAFT, " + tv,
              "weights": os.path.basename(args.weights), "iterations": str(ITERS)}

    u1 = load_image(os.path.join(args.data, "flow/middlebury_urban/frame10.png"))
    u2 = load_image(os.path.join(args.data, "flow/middlebury_urban/frame11.png"))
    check_loop(model, u1[..., :160, :224], u2[..., :160, :224])
    out = run(model, u1, u2, ITERS)
    gt = read_flo(os.path.join(args.data, "flow/middlebury_urban/flow10.flo"))
    e = epe(out["flow_up"], gt)
    print("RAFT-small (torchvision reference), Urban, %d iterations: EPE %.4f px" % (ITERS, e))
    roft_weights.write_safetensors(os.path.join(args.out, "small_urban.safetensors"),
                                   to_numpy({"flow_up": out["flow_up"][0], "flow_low": out["flow_low"][0]}),
                                   dict(common, epe="%.6f" % e))

    e1 = load_image(os.path.join(args.data, "flow/euroc_v2_pair/LK1.png"))
    e2 = load_image(os.path.join(args.data, "flow/euroc_v2_pair/LK2.png"))
    out = run(model, e1, e2, ITERS)
    roft_weights.write_safetensors(os.path.join(args.out, "small_euroc.safetensors"),
                                   to_numpy({"flow_up": out["flow_up"][0], "flow_low": out["flow_low"][0]}), common)

    refs = stage_refs(model, u1[..., 200:360, 300:524], u2[..., 200:360, 300:524], seed=1)
    roft_weights.write_safetensors(os.path.join(args.out, "small_stages.safetensors"), to_numpy(refs), common)

    refs = warm_start_refs(model, u1[..., 100:230, 50:220], u2[..., 100:230, 50:220])
    roft_weights.write_safetensors(os.path.join(args.out, "small_warm.safetensors"), to_numpy(refs), common)
    print("wrote", args.out)


def randomize_large(seed):
    torch.manual_seed(seed)
    model = raft_large(weights=None)
    g = torch.Generator().manual_seed(seed)
    bn = {n for n, m in model.named_modules() if isinstance(m, torch.nn.BatchNorm2d)}
    with torch.no_grad():
        for name, p in model.state_dict().items():
            module, _, param = name.rpartition(".")
            if param == "num_batches_tracked":
                continue
            if module in bn:
                if param == "running_var":
                    p.copy_(0.5 + torch.rand(p.shape, generator=g))
                elif param == "running_mean":
                    p.copy_(0.2 * torch.randn(p.shape, generator=g))
                else:  # affine weight around 1, bias around 0
                    p.copy_((1.0 if param == "weight" else 0.0) + 0.1 * torch.randn(p.shape, generator=g))
            elif param == "bias":
                p.copy_(0.05 * torch.randn(p.shape, generator=g))
            else:  # conv weight: He-uniform like PyTorch's default init
                b = (3.0 / p[0].numel()) ** 0.5
                p.copy_((2 * torch.rand(p.shape, generator=g) - 1) * b)
    return model.eval()


def princeton_state_dict(canonical):
    """The princeton-vl layout of canonical weights, with its duplicated norm3/norm4 entries."""
    sd = collections.OrderedDict()
    for k, v in canonical.items():
        t = torch.from_numpy(np.array(v))
        sd["module." + k] = t
        if ".downsample.1." in k:
            sd["module." + k.replace(".downsample.1.", ".norm3.")] = t.clone()
        if k.endswith("running_var"):
            sd["module." + k.replace("running_var", "num_batches_tracked")] = torch.tensor(0)
    return sd


def make_large(args):
    os.makedirs(args.out, exist_ok=True)
    model = randomize_large(args.seed)
    tv_path = os.path.join(args.out, "raft_large_random_torchvision.pth")
    torch.save(model.state_dict(), tv_path)
    _, _, canonical = roft_weights.to_canonical(model.state_dict())
    pv_path = os.path.join(args.out, "raft_large_random_princeton.pth")
    torch.save(princeton_state_dict(canonical), pv_path, _use_new_zipfile_serialization=False)  # legacy
    for src, dst in [(tv_path, "raft_large_random_torchvision.safetensors"),
                     (pv_path, "raft_large_random_princeton.safetensors")]:
        convert_checkpoint.convert(src, os.path.join(args.out, dst))
    a, _ = roft_weights.read_safetensors(os.path.join(args.out, "raft_large_random_torchvision.safetensors"))
    b, _ = roft_weights.read_safetensors(os.path.join(args.out, "raft_large_random_princeton.safetensors"))
    assert list(a) == list(b) and all(np.array_equal(a[k], b[k]) for k in a), "layouts disagree"
    model = build_model("raft-large", a)
    g = torch.Generator().manual_seed(args.seed + 1)
    img1 = torch.randint(0, 256, (1, 3, 128, 160), generator=g).float()
    img1 = F.avg_pool2d(F.pad(img1, (2, 2, 2, 2), mode="replicate"), 5, stride=1)  # smooth texture
    img2 = torch.roll(img1, shifts=(2, -3), dims=(2, 3))
    check_loop(model, img1, img2)
    refs = stage_refs(model, img1, img2, seed=2)
    meta = {"generator": "weights_tools/make_reference.py", "seed": str(args.seed), "iterations": str(ITERS)}
    roft_weights.write_safetensors(os.path.join(args.out, "large_stages.safetensors"), to_numpy(refs), meta)
    refs = warm_start_refs(model, img1[..., :130, :150], img2[..., :130, :150])
    roft_weights.write_safetensors(os.path.join(args.out, "large_warm.safetensors"), to_numpy(refs), meta)
    print("wrote", args.out)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("which", choices=["small", "large"])
    ap.add_argument("--weights", default="weights/raft-small.safetensors")
    ap.add_argument("--data", default="tests/data", help="folder with flow/middlebury_urban and flow/euroc_v2_pair")
    ap.add_argument("--out", required=True)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--threads", type=int, default=2)
    a = ap.parse_args()
    torch.set_num_threads(a.threads)
    make_small(a) if a.which == "small" else make_large(a)


if __name__ == "__main__":
    main()
