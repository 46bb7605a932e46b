#!/usr/bin/python3
"""How far the tracks of a still camera drift: the net motion of each long track, per frame.

    /usr/bin/python3 bench/still_drift.py FEATURES_CSV [FEATURES_CSV ...] [--groundtruth GT.csv]
                                          [--min-length N] [--frames N] [--json OUT]

Each FEATURES_CSV is roft_track's (or roft_vio's) feature message (`timestamp_ns,id,u,v,...`). Over the
first --frames frames of the file (default: all), every track observed in at least --min-length of them
(default 30) is scored by its net motion |uv_last - uv_first| / (frames between them), in pixels per
frame: on a camera that does not move the true motion is zero, so this is the drift the tracker adds
(consecutive frames of a still camera are nearly the same image, and a flow's error at a point repeats
frame after frame). Reported per file: the number of tracks scored, the median, mean and 90th percentile
of that rate, and the mean signed motion (a common bias, px per frame).

--groundtruth: the sequence's EuRoC state CSV (`#timestamp, p_RS_R_x, ..., q_RS_w, ...`): the body's
largest translation and rotation from its first pose over the scored frames are printed, so a reader
sees how still the camera was (a rotation of 0.01 deg moves an image point about 0.08 px at EuRoC's
focal length of 458 px).
The motion-capture orientation cannot be subtracted instead: at V1_01's start it moves 0.1-0.2 deg
from frame to frame and back (0.03 px per frame over 40 frames), more than both trackers' net motion
(0.002 px per frame), so it is Vicon's noise, not the camera's; on a rendered still camera
(bench/track_vs_truth.py) the truth is exact.
Independent of the C++ code (numpy only).
"""
import json
import sys
from pathlib import Path

import numpy as np


def read_features(path):
    rows = []
    with open(path) as f:
        header = f.readline().strip().split(",")
        need = ["timestamp_ns", "id", "u", "v"]
        if header[:4] != need:
            sys.exit(f"{path}: line 1: expected the header to start with {','.join(need)}, got {','.join(header[:4])}")
        for n, line in enumerate(f, start=2):
            p = line.strip().split(",")
            if len(p) < 4:
                sys.exit(f"{path}: line {n}: expected at least 4 fields (timestamp_ns,id,u,v), got {len(p)}")
            try:
                rows.append((int(p[0]), int(p[1]), float(p[2]), float(p[3])))
            except ValueError:
                sys.exit(f"{path}: line {n}: expected integers timestamp_ns,id and numbers u,v, got {line.strip()!r}")
    if not rows:
        sys.exit(f"{path}: no feature rows")
    return rows


def still_drift(rows, min_length, max_frames):
    stamps = sorted({r[0] for r in rows})
    if max_frames:
        stamps = stamps[:max_frames]
    frame_of = {t: i for i, t in enumerate(stamps)}
    tracks = {}
    for t, fid, u, v in rows:
        if t in frame_of:
            tracks.setdefault(fid, []).append((frame_of[t], u, v))
    rates, signed = [], []
    for obs in tracks.values():
        if len(obs) < min_length:
            continue
        obs.sort()
        (k0, u0, v0), (k1, u1, v1) = obs[0], obs[-1]
        d = np.array([u1 - u0, v1 - v0]) / (k1 - k0)
        rates.append(float(np.hypot(*d)))
        signed.append(d)
    out = {"frames": len(stamps), "first_ns": stamps[0], "last_ns": stamps[-1], "tracks": len(rates)}
    if rates:
        r = np.array(rates)
        out.update(median_px_per_frame=float(np.median(r)), mean_px_per_frame=float(np.mean(r)),
                   p90_px_per_frame=float(np.percentile(r, 90)),
                   mean_signed_px_per_frame=[float(x) for x in np.mean(np.array(signed), axis=0)])
    return out


def read_groundtruth(path):
    data = []
    for n, line in enumerate(open(path), start=1):
        if line.startswith("#") or not line.strip():
            continue
        p = line.strip().split(",")
        try:
            data.append([float(x) for x in p[:8]])
        except ValueError:
            sys.exit(f"{path}: line {n}: expected numbers (timestamp, p xyz, q wxyz), got {line.strip()!r}")
    if not data:
        sys.exit(f"{path}: no ground-truth rows")
    return np.array(data)


def groundtruth_motion(g, t0, t1, path):
    g = g[(g[:, 0] >= t0 - 1e6) & (g[:, 0] <= t1 + 1e6)]
    if len(g) == 0:
        sys.exit(f"{path}: no ground truth between {t0} and {t1} ns")
    trans = float(np.max(np.linalg.norm(g[:, 1:4] - g[0, 1:4], axis=1)))
    q = g[:, 4:8] / np.linalg.norm(g[:, 4:8], axis=1, keepdims=True)
    dots = np.clip(np.abs(q @ q[0]), 0, 1)
    rot = float(np.degrees(np.max(2 * np.arccos(dots))))
    return {"max_translation_m": trans, "max_rotation_deg": rot, "poses": int(len(g))}


def main(argv):
    files, gt, min_length, frames, json_out = [], None, 30, 0, None
    i = 0
    while i < len(argv):
        a = argv[i]
        if a in ("--groundtruth", "--min-length", "--frames", "--json"):
            if i + 1 >= len(argv):
                sys.exit(f"{a} needs a value")
            v = argv[i + 1]
            if a == "--groundtruth":
                gt = v
            elif a == "--json":
                json_out = v
            else:
                try:
                    n = int(v)
                except ValueError:
                    sys.exit(f"{a}: expected an integer, got {v!r}")
                if n < (2 if a == "--min-length" else 0):
                    sys.exit(f"{a}: expected >= {2 if a == '--min-length' else 0}, got {n}")
                if a == "--min-length":
                    min_length = n
                else:
                    frames = n
            i += 2
        elif a.startswith("--"):
            sys.exit(f"unknown option {a}")
        else:
            files.append(a)
            i += 1
    if not files:
        sys.exit(__doc__)
    g = read_groundtruth(gt) if gt else None
    results = {}
    for f in files:
        r = still_drift(read_features(f), min_length, frames)
        if gt:
            r["groundtruth"] = groundtruth_motion(g, r["first_ns"], r["last_ns"], gt)
        results[f] = r
        line = f"{f}: {r['frames']} frames, {r['tracks']} tracks of >= {min_length} frames"
        if r["tracks"]:
            line += (f": net motion median {r['median_px_per_frame']:.4f}, mean {r['mean_px_per_frame']:.4f},"
                     f" p90 {r['p90_px_per_frame']:.4f} px/frame; mean signed ({r['mean_signed_px_per_frame'][0]:+.4f},"
                     f" {r['mean_signed_px_per_frame'][1]:+.4f})")
        if gt:
            m = r["groundtruth"]
            line += f"; body moved at most {m['max_translation_m'] * 1000:.2f} mm, {m['max_rotation_deg']:.3f} deg"
        print(line)
    if json_out:
        Path(json_out).write_text(json.dumps(results, indent=1) + "\n")


if __name__ == "__main__":
    main(sys.argv[1:])
