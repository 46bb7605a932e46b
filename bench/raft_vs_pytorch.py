#!/usr/bin/python3
"""RAFT-small (or -large) at 480x752, 12 iterations, 2 threads: roft vs PyTorch, alternating, one run.

    /usr/bin/python3 bench/raft_vs_pytorch.py [--model small|large] [--rounds 5] [--threads 2]
                                              [--bench build/bench/bench_raft]

Input: the real EuRoC pair (tests/data/flow/euroc_v2_pair), grayscale replicated to RGB.
Weights: the pretrained RAFT-small (weights/raft-small.safetensors); for RAFT-large, seeded random
weights from weights_tools/make_reference.py (no pretrained RAFT-large is available; the timing
does not depend on the values).
PyTorch: torchvision's RAFT (the tests' reference), torch.inference_mode(), torch.set_num_threads,
in its best configuration here: Debian's libopenblas0-pthread installed (scripts/install_deps.sh),
and for the PyTorch process alone OPENBLAS_CORETYPE / OPENBLAS_L2_SIZE unset and glibc's
allocator kept from returning memory (MALLOC_MMAP_MAX_=0 MALLOC_TRIM_THRESHOLD_=68719476736
MALLOC_TOP_PAD_=268435456). Its convolutions run through oneDNN (MKL-DNN 2.6).
roft: Google Benchmark RaftSmallEuRoC/12 (or RaftLargeEuRoC) with OMP_NUM_THREADS=threads.
Each round runs roft, then PyTorch (each: one warm-up, then 3 timed runs); the medians over all
rounds and their ratio are printed.
"""
import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)

TORCH_WORKER = r"""
import os, sys, time, json
sys.path.insert(0, os.path.join(ROOT, "weights_tools"))
import torch, make_reference, roft_weights
torch.set_num_threads(THREADS)
if MODEL == "small":
    canonical, _ = roft_weights.read_safetensors(os.path.join(ROOT, "weights", "raft-small.safetensors"))
    model = make_reference.build_model("raft-small", canonical)
else:
    model = make_reference.randomize_large(0)
d = os.path.join(ROOT, "tests", "data", "flow", "euroc_v2_pair")
a = make_reference.normalize(make_reference.load_image(os.path.join(d, "LK1.png")))
b = make_reference.normalize(make_reference.load_image(os.path.join(d, "LK2.png")))
times = []
with torch.inference_mode():
    model(a, b, num_flow_updates=12)
    for _ in range(3):
        t = time.perf_counter()
        model(a, b, num_flow_updates=12)
        times.append(time.perf_counter() - t)
print(json.dumps({"times": times, "torch": torch.__version__}))
"""


def torch_round(model, threads):
    env = dict(os.environ, MALLOC_MMAP_MAX_="0", MALLOC_TRIM_THRESHOLD_="68719476736", MALLOC_TOP_PAD_="268435456")
    env.pop("OPENBLAS_CORETYPE", None)
    env.pop("OPENBLAS_L2_SIZE", None)
    code = TORCH_WORKER.replace("ROOT", repr(ROOT)).replace("THREADS", str(threads)).replace("MODEL", repr(model))
    out = subprocess.run(["/usr/bin/python3", "-c", code], env=env, check=True, capture_output=True, text=True).stdout
    r = json.loads(out.strip().splitlines()[-1])
    return r["times"], r["torch"]


def roft_round(bench, model, threads):
    env = dict(os.environ, OMP_NUM_THREADS=str(threads))
    name = "RaftSmallEuRoC/12" if model == "small" else "RaftLargeEuRoC"
    out = subprocess.run([bench, "--benchmark_filter=%s$|%s/" % (name, name), "--benchmark_format=json",
                          "--benchmark_repetitions=3", "--benchmark_min_time=0.01"],
                         env=env, check=True, capture_output=True, text=True).stdout
    runs = [b for b in json.loads(out)["benchmarks"] if b.get("run_type") == "iteration"]
    return [b["real_time"] / 1e3 for b in runs]  # ms -> s


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--bench", default=os.path.join(ROOT, "build", "bench", "bench_raft"))
    ap.add_argument("--model", choices=["small", "large"], default="small")
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--rounds", type=int, default=5)
    a = ap.parse_args()
    ours, theirs, version = [], [], "?"
    for r in range(a.rounds):
        ours += roft_round(a.bench, a.model, a.threads)
        t, version = torch_round(a.model, a.threads)
        theirs += t
        print("round %d: roft %s s, PyTorch %s s" % (r + 1, " ".join("%.3f" % x for x in ours[-3:]),
                                                     " ".join("%.3f" % x for x in t)), flush=True)
    mo, mt = statistics.median(ours), statistics.median(theirs)
    print("RAFT-%s 480x752, 12 iterations, %d threads, medians of %d runs each:" % (a.model, a.threads, len(ours)))
    print("  roft              %.3f s" % mo)
    print("  PyTorch %-9s %.3f s" % (version, mt))
    print("  speed-up (PyTorch / roft): %.2fx" % (mt / mo))


if __name__ == "__main__":
    main()
