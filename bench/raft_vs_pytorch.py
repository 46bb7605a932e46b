#!/usr/bin/python3
"""RAFT-small at 480x752 (the real EuRoC pair), 12 iterations: roft vs PyTorch, same run.

    /usr/bin/python3 bench/raft_vs_pytorch.py [--bench build/bench/bench_raft] [--threads 2] [--reps 5]

Times torchvision's RAFT-small (the reference the tests compare against; same weights, same
grayscale-as-RGB input, inference mode, torch.set_num_threads(threads)) for `reps` runs after one
warm-up, then runs roft's Google Benchmark `RaftSmallEuRoC/12` with OMP_NUM_THREADS=threads, and
prints both medians and their ratio.
"""
import argparse
import json
import os
import statistics
import subprocess
import sys
import time

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
sys.path.insert(0, os.path.join(ROOT, "weights_tools"))


def torch_time(threads, reps):
    import torch
    import make_reference
    import roft_weights
    torch.set_num_threads(threads)
    canonical, _ = roft_weights.read_safetensors(os.path.join(ROOT, "weights", "raft-small.safetensors"))
    model = make_reference.build_model("raft-small", canonical)
    d = os.path.join(ROOT, "tests", "data", "flow", "euroc_v2_pair")
    a = make_reference.normalize(make_reference.load_image(os.path.join(d, "LK1.png")))
    b = make_reference.normalize(make_reference.load_image(os.path.join(d, "LK2.png")))
    times = []
    with torch.inference_mode():
        model(a, b, num_flow_updates=12)
        for _ in range(reps):
            t = time.perf_counter()
            model(a, b, num_flow_updates=12)
            times.append(time.perf_counter() - t)
    return statistics.median(times), torch.__version__


def roft_time(bench, threads, reps):
    env = dict(os.environ, OMP_NUM_THREADS=str(threads))
    out = subprocess.run([bench, "--benchmark_filter=RaftSmallEuRoC/12", "--benchmark_format=json",
                          "--benchmark_repetitions=%d" % reps, "--benchmark_min_time=0.1"],
                         env=env, check=True, capture_output=True, text=True).stdout
    runs = [b for b in json.loads(out)["benchmarks"] if b.get("run_type") == "iteration"]
    return statistics.median(b["real_time"] for b in runs) / 1e3  # ms -> s


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--bench", default=os.path.join(ROOT, "build", "bench", "bench_raft"))
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--reps", type=int, default=5)
    a = ap.parse_args()
    ours = roft_time(a.bench, a.threads, a.reps)
    theirs, version = torch_time(a.threads, a.reps)
    print("RAFT-small 480x752, 12 iterations, %d threads, median of %d:" % (a.threads, a.reps))
    print("  roft            %.3f s" % ours)
    print("  PyTorch %-7s %.3f s" % (version, theirs))
    print("  ratio roft/PyTorch %.2f" % (ours / theirs))


if __name__ == "__main__":
    main()
