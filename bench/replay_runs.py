#!/usr/bin/python3
"""Replays every finished run of an experiment's runs folder with a config variant, and compares.

    /usr/bin/python3 bench/replay_runs.py RUNS OUT --set KEY=VALUE [--set KEY=VALUE ...]
        [--build build] [--data sim_data/exp] [--jobs 2] [--threshold 0.002]

RUNS is a `bench/experiment.py` runs folder (sim_data/exp_runs_*): each run folder
RUNS/SEED/SEQUENCE/TRACKER that finished (metrics.json or failed.txt) and kept its features.csv is
replayed by `roft_vio --replay` (the estimator alone on the recorded feature messages, seconds per run)
with the run's committed config (examples/config/euroc_mono_imu.yaml, or umavi_cam2_mono_imu.yaml for
umavi_s* folders) in which every KEY given by --set has VALUE instead; the sequence is DATA/SEED/SEQUENCE.
The replays go to OUT/SEED/SEQUENCE/TRACKER (a replay already there is kept). Then it prints, per run,
the recorded ATE RMSE (metrics.json, m; "never" if the estimator never initialized) and resets against
the replay's, marks those that differ by more than --threshold m or in resets, and counts them.

A run recorded with `roft_vio --frames N` must not be replayed here: the replay covers the whole sequence,
and the frames after N, without messages, reset the estimator ("only 0 features tracked"); the
experiment's runs cover their sequences. Use the binary that tracked the runs (the experiment's --build): a different build can differ in
floating-point round-off (about 1e-8 m), the same one reproduces an unchanged config to the bit.
Example (what the scale check changed, docs/estimator.md):
    bench/replay_runs.py sim_data/exp_runs_s9 /tmp/nocheck --set init_max_scale_rel_std=0 --build build-exp
"""
import argparse
import concurrent.futures
import json
import re
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
CONFIG_DIR = ROOT / "examples" / "config"


def variant(config, settings):
    """The text of examples/config/CONFIG with each top-level KEY: set to VALUE; a KEY the file does not
    have is an error naming the file and the key."""
    path = CONFIG_DIR / config
    text = path.read_text()
    for key, value in settings:
        pattern = re.compile(rf"^{re.escape(key)}:[^\n]*$", re.M)
        if not pattern.search(text):
            raise SystemExit(f"replay_runs: {path}: no top-level key '{key}' to --set (expected one of the "
                             f"file's 'key: value' lines)")
        text = pattern.sub(f"{key}: {value}", text, count=1)
    return text


def parse_set(s):
    if "=" not in s or not s.split("=", 1)[0]:
        raise argparse.ArgumentTypeError(f"--set expects KEY=VALUE, got '{s}'")
    k, v = s.split("=", 1)
    return k.strip(), v.strip()


def outcome(run_dir):
    """(ATE RMSE in m or None when never initialized, resets) of a run or replay folder."""
    m = run_dir / "metrics.json"
    if m.exists():
        j = json.loads(m.read_text())
        return j["ate_rmse"], j.get("resets", 0)
    return None, None


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("runs")
    ap.add_argument("out")
    ap.add_argument("--set", dest="settings", type=parse_set, action="append", required=True, metavar="KEY=VALUE")
    ap.add_argument("--build", default=str(ROOT / "build"))
    ap.add_argument("--data", default=str(ROOT / "sim_data" / "exp"))
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--threshold", type=float, default=0.002, help="m of ATE RMSE that counts as a change")
    args = ap.parse_args()
    runs, out, data = Path(args.runs), Path(args.out), Path(args.data)
    vio = Path(args.build) / "examples" / "roft_vio"
    if not runs.is_dir():
        raise SystemExit(f"replay_runs: {runs}: no such runs folder")
    if not vio.exists():
        raise SystemExit(f"replay_runs: {vio}: no roft_vio there (build it, or pass the experiment's --build)")
    # The variants are written beside the originals: a config names its camera file relative to itself.
    texts = {c: variant(c, args.settings) for c in ("euroc_mono_imu.yaml", "umavi_cam2_mono_imu.yaml")}
    tmp = {}
    for config, text in texts.items():
        f = tempfile.NamedTemporaryFile("w", dir=CONFIG_DIR, prefix=".replay_", suffix="_" + config, delete=False)
        f.write(text)
        f.close()
        tmp[config] = Path(f.name)
    todo, skipped = [], []
    try:
        for features in sorted(runs.glob("*/*/*/features.csv")):
            run = features.parent
            if not ((run / "metrics.json").exists() or (run / "failed.txt").exists()):
                continue  # not finished
            rel = run.relative_to(runs)
            seq = data / rel.parts[0] / rel.parts[1]
            if not (seq / "mav0").is_dir():
                skipped.append(f"{rel}: its sequence {seq} is missing (--data?)")
                continue
            config = tmp["umavi_cam2_mono_imu.yaml" if rel.parts[0].startswith("umavi") else "euroc_mono_imu.yaml"]
            todo.append((rel, seq, config))

        def replay(item):
            rel, seq, config = item
            o = out / rel
            if (o / "replay_rc").exists():
                return
            o.mkdir(parents=True, exist_ok=True)
            with open(o / "roft_vio.log", "w") as log:
                rc = subprocess.run([str(vio), "--dataset", str(seq), "--config", str(config), "--out", str(o),
                                     "--replay", str(runs / rel / "features.csv")],
                                    stdout=log, stderr=subprocess.STDOUT).returncode
            (o / "replay_rc").write_text(f"{rc}\n")

        with concurrent.futures.ThreadPoolExecutor(max_workers=max(1, args.jobs)) as pool:
            list(pool.map(replay, todo))
    finally:
        for f in tmp.values():
            f.unlink(missing_ok=True)

    def fmt(o):
        return "never" if o[0] is None else f"{o[0]:.4f}" + (f" r{o[1]}" if o[1] else "")
    moved = better = worse = 0
    print(f"{'run':52s} {'recorded':>12s}    {'replayed':>12s}   ({', '.join(k + '=' + v for k, v in args.settings)})")
    for rel, _, _ in todo:
        a, b = outcome(runs / rel), outcome(out / rel)
        if a[0] is not None and b[0] is not None:
            changed = abs(a[0] - b[0]) > args.threshold or a[1] != b[1]
            if abs(a[0] - b[0]) > args.threshold:
                better += b[0] < a[0]
                worse += b[0] > a[0]
        else:
            changed = a[0] != b[0]
        moved += changed
        print(f"{str(rel):52s} {fmt(a):>12s} {'->' if not changed else '=>'} {fmt(b):>12s}")
    for s in skipped:
        print(f"replay_runs: skipped {s}", file=sys.stderr)
    print(f"{len(todo)} runs replayed: {moved} changed (=>; ATE by more than {args.threshold} m, resets, or "
          f"initializing at all); the replay's ATE lower in {better}, higher in {worse}")


if __name__ == "__main__":
    main()
