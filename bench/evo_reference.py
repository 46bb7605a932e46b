#!/usr/bin/env python3
"""An independent numpy implementation of evo's trajectory metrics, to cross-check roft::eval.

evo (github.com/MichaelGrupp/evo) is not installable here; this re-implements, from evo's
documented semantics, what `evo_ape` and `evo_rpe` compute for the translation part:

  reading      TUM rows `t x y z qx qy qz qw` (t float seconds) or EuRoC CSV rows
               `timestamp_ns, p_xyz, q_wxyz, ...` (t = ns / 1e9, float), every row kept (also rows
               repeating a timestamp), quaternions normalized (evo's quaternion_matrix does)
  association  evo.core.sync.associate_trajectories: the shorter trajectory (the estimate on a
               tie) is matched into the longer; for each of its stamps the argmin of |t_long +
               offset - t| over the longer one, kept when <= t_max_diff (0.01 s); offset on the
               estimate's stamps
  alignment    evo.core.geometry.umeyama_alignment (numpy SVD), applied as scale then SE(3);
               align_origin: T_ref[0] inv(T_est[0]) on the left, after Umeyama
  APE          |p_est - p_ref| per matched pose
  RPE          E = inv(inv(Q_i) Q_j) inv(P_i) P_j, |trans(E)|; pairs from the estimate (or the
               reference) by evo.core.filters.filter_pairs_by_index / filter_pairs_by_path
  statistics   rmse, mean, median, std (ddof 0), min, max, sse

It shares no code with roft. Run with Debian's /usr/bin/python3 (numpy).

  evo_reference.py GT EST [--align se3|sim3|scale|none] [--origin] [--delta D] [--delta-unit f|m] ...
      prints one JSON object with roft_eval --json's keys
  evo_reference.py --compare ROFT_EVAL [--data DATA_DIR] [--rtol 1e-9] [--markdown]
      runs both on the peer trajectories of DATA_DIR/peers (default: the project's tests/data) against
      the ground truth of DATA_DIR/euroc/groundtruth in several settings, compares
      every statistic, prints a table; exit status 1 on any difference beyond rtol
"""
import argparse
import json
import os
import subprocess
import sys

import numpy as np


# --- reading --------------------------------------------------------------------------------

def read_trajectory(path):
    """(stamps [s] float64, xyz n x 3, quat_wxyz n x 4 normalized)."""
    with open(path) as f:
        rows = [line.strip() for line in f]
    rows = [r for r in rows if r and not r.startswith("#")]
    if not rows:
        raise ValueError(path + ": no data rows")
    if path.lower().endswith(".csv") or "," in rows[0]:
        mat = np.array([[float(v) for v in r.split(",")] for r in rows])
        stamps = mat[:, 0] / 1e9
        xyz = mat[:, 1:4]
        quat = mat[:, 4:8]
    else:
        mat = np.array([[float(v) for v in r.split()] for r in rows])
        stamps = mat[:, 0]
        xyz = mat[:, 1:4]
        quat = np.roll(mat[:, 4:8], 1, axis=1)  # x y z w -> w x y z
    quat = quat / np.linalg.norm(quat, axis=1)[:, None]
    return stamps, xyz, quat


def rotation_matrix(q):
    w, x, y, z = q
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                     [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                     [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])


def se3(R, t):
    T = np.eye(4)
    T[:3, :3] = R
    T[:3, 3] = t
    return T


def poses_of(xyz, quat):
    return [se3(rotation_matrix(q), p) for p, q in zip(xyz, quat)]


# --- evo's steps ----------------------------------------------------------------------------

def associate(t_ref, t_est, max_diff=0.01, offset=0.0):
    """Index arrays (ref, est) of the matched pairs."""
    est_longer = len(t_est) > len(t_ref)
    t_long, t_short = (t_est, t_ref) if est_longer else (t_ref, t_est)
    shifted = t_long + (offset if est_longer else -offset)
    idx_short, idx_long = [], []
    for i, t in enumerate(t_short):
        diffs = np.abs(shifted - t)
        j = int(np.argmin(diffs))
        if diffs[j] <= max_diff:
            idx_short.append(i)
            idx_long.append(j)
    if not idx_short:
        raise ValueError("found no matching timestamps")
    if est_longer:
        return np.array(idx_short), np.array(idx_long)
    return np.array(idx_long), np.array(idx_short)


def umeyama(x, y, with_scale):
    """x, y: 3 x n. Returns R, t, c with y ~ c R x + t."""
    m, n = x.shape
    mx, my = x.mean(axis=1), y.mean(axis=1)
    sigma_x = np.sum((x - mx[:, None]) ** 2) / n
    cov = (y - my[:, None]) @ (x - mx[:, None]).T / n
    u, d, vt = np.linalg.svd(cov)
    if np.count_nonzero(d > np.finfo(d.dtype).eps) < m - 1:
        raise ValueError("degenerate covariance rank, Umeyama alignment is not possible")
    s = np.eye(m)
    if np.linalg.det(u) * np.linalg.det(vt) < 0:
        s[m - 1, m - 1] = -1
    R = u @ s @ vt
    c = np.trace(np.diag(d) @ s) / sigma_x if with_scale else 1.0
    return R, my - c * R @ mx, c


def align(ref_poses, est_poses, mode, origin, n_to_align=-1):
    scale = 1.0
    est = [P.copy() for P in est_poses]
    if mode != "none":
        n = len(est) if n_to_align == -1 else n_to_align
        x = np.array([P[:3, 3] for P in est[:n]]).T
        y = np.array([Q[:3, 3] for Q in ref_poses[:n]]).T
        R, t, c = umeyama(x, y, mode in ("sim3", "scale"))
        scale = c
        for P in est:
            P[:3, 3] *= c  # evo: scale() ...
        if mode != "scale":
            T = se3(R, t)
            est = [T @ P for P in est]  # ... then transform()
    if origin:
        T = ref_poses[0] @ np.linalg.inv(est[0])
        est = [T @ P for P in est]
    return est, scale


def pairs_by_index(n, delta, all_pairs):
    if all_pairs:
        return [(i, i + delta) for i in range(n) if i + delta < n]
    ids = np.arange(0, n, delta)
    return list(zip(ids[:-1], ids[1:]))


def pairs_by_path(positions, delta, tol, all_pairs):
    if all_pairs:
        dist = np.concatenate(([0.0], np.cumsum(np.linalg.norm(positions[:-1] - positions[1:], axis=1))))
        out = []
        for i in range(dist.size - 1):
            here = dist[i + 1:] - dist[i]
            c = int(np.argmin(np.abs(here - delta)))
            if abs(here[c] - delta) > tol:
                continue
            out.append((i, c + i + 1))
        return out
    ids, path, prev = [], 0.0, positions[0]
    for i, p in enumerate(positions):
        path += np.linalg.norm(p - prev)
        prev = p
        if path >= delta:
            ids.append(i)
            path = 0.0
    return list(zip(ids[:-1], ids[1:]))


def stats(e):
    e = np.asarray(e)
    return {"rmse": float(np.sqrt(np.mean(e ** 2))), "mean": float(np.mean(e)), "median": float(np.median(e)),
            "std": float(np.std(e)), "min": float(np.min(e)), "max": float(np.max(e)), "sse": float(np.sum(e ** 2))}


def evaluate(gt_path, est_path, align_mode="se3", origin=False, delta=1.0, delta_unit="f", all_pairs=False,
             pairs_from_reference=False, t_max_diff=0.01, t_offset=0.0, n_to_align=-1, delta_tol=0.1):
    t_ref, xyz_ref, q_ref = read_trajectory(gt_path)
    t_est, xyz_est, q_est = read_trajectory(est_path)
    i_ref, i_est = associate(t_ref, t_est, t_max_diff, t_offset)
    ref = poses_of(xyz_ref[i_ref], q_ref[i_ref])
    est = poses_of(xyz_est[i_est], q_est[i_est])
    est, scale = align(ref, est, align_mode, origin, n_to_align)
    ape = [np.linalg.norm(P[:3, 3] - Q[:3, 3]) for P, Q in zip(est, ref)]
    base = ref if pairs_from_reference else est
    if delta_unit == "f":
        pairs = pairs_by_index(len(base), int(delta), all_pairs)
    else:
        pairs = pairs_by_path(np.array([P[:3, 3] for P in base]), delta, delta * delta_tol, all_pairs)
    if not pairs:
        raise ValueError("empty index list")
    rpe = []
    for i, j in pairs:
        Q_rel = np.linalg.inv(ref[i]) @ ref[j]
        P_rel = np.linalg.inv(est[i]) @ est[j]
        E = np.linalg.inv(Q_rel) @ P_rel
        rpe.append(np.linalg.norm(E[:3, 3]))
    out = {"matched": len(i_ref), "pairs": len(pairs), "scale": float(scale)}
    for name, values in (("ate", ape), ("rpe", rpe)):
        for k, v in stats(values).items():
            out[name + "_" + k] = v
    return out


# --- the cross-check ------------------------------------------------------------------------

def peer_pairs(data):
    gt = os.path.join(data, "euroc", "groundtruth")
    vins = os.path.join(data, "peers", "vins_mono_rpg")
    evo = os.path.join(data, "peers", "evo")
    return [
        ("VINS-Mono MH_05", os.path.join(gt, "MH_05_difficult.csv"), os.path.join(vins, "MH_05_stamped_traj_estimate.txt")),
        ("VINS-Mono V2_03", os.path.join(gt, "V2_03_difficult.csv"), os.path.join(vins, "V2_03_stamped_traj_estimate.txt")),
        ("VINS-Mono MH_01 (30 s window)", os.path.join(gt, "MH_01_excerpt_30s.tum"),
         os.path.join(vins, "MH_01_stamped_traj_estimate.txt")),
        ("evo's V102 pair", os.path.join(evo, "V102_groundtruth.csv"), os.path.join(evo, "V102.txt")),
        ("OpenVINS V1_01", os.path.join(gt, "V1_01_easy.csv"), os.path.join(evo, "V101_openvins.txt")),
    ]


SETTINGS = [  # (name, evaluate kwargs, roft_eval flags)
    ("se3, delta 1 f", {}, []),
    ("sim3, delta 1 f", {"align_mode": "sim3"}, ["--align", "sim3"]),
    ("none + origin, delta 10 f", {"align_mode": "none", "origin": True, "delta": 10},
     ["--align", "none", "--origin", "--delta", "10"]),
    ("sim3, delta 1 m", {"align_mode": "sim3", "delta": 1.0, "delta_unit": "m"},
     ["--align", "sim3", "--delta", "1", "--delta-unit", "m"]),
    ("se3, delta 0.5 m all pairs, from ref", {"delta": 0.5, "delta_unit": "m", "all_pairs": True, "pairs_from_reference": True},
     ["--delta", "0.5", "--delta-unit", "m", "--all-pairs", "--pairs-from-reference"]),
]

KEYS = ["ate_rmse", "ate_mean", "ate_median", "ate_std", "ate_min", "ate_max", "ate_sse", "rpe_rmse", "rpe_mean",
        "rpe_median", "rpe_std", "rpe_min", "rpe_max", "rpe_sse", "scale"]


def compare(binary, data, rtol, markdown):
    worst, failures, rows = 0.0, [], []
    for label, gt, est in peer_pairs(data):
        for sname, kwargs, flags in SETTINGS:
            ref = evaluate(gt, est, **kwargs)
            proc = subprocess.run([binary, gt, est, "--json"] + flags, capture_output=True, text=True)
            if proc.returncode != 0:
                failures.append("%s / %s: roft_eval exited %d: %s" % (label, sname, proc.returncode, proc.stderr.strip()))
                continue
            got = json.loads(proc.stdout)
            for k in ("matched", "pairs"):
                if got[k] != ref[k]:
                    failures.append("%s / %s: %s roft %d vs numpy %d" % (label, sname, k, got[k], ref[k]))
            rel = 0.0
            for k in KEYS:
                a, b = got[k], ref[k]
                d = abs(a - b) / max(abs(a), abs(b), 1e-300)
                rel = max(rel, d)
                if abs(a - b) > rtol * max(abs(a), abs(b)) + 1e-15:
                    failures.append("%s / %s: %s roft %.17g vs numpy %.17g (rel %.2e)" % (label, sname, k, a, b, d))
            worst = max(worst, rel)
            rows.append((label, sname, got, rel))
    if markdown:
        print("| trajectory | setting | matched | ATE rmse [m] | ATE mean | ATE median | ATE max | RPE pairs | RPE rmse [m] | "
              "RPE mean | RPE median | RPE max | scale | max rel. diff. vs numpy |")
        print("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    for label, sname, g, rel in rows:
        if markdown:
            print("| %s | %s | %d | %.6f | %.6f | %.6f | %.6f | %d | %.6f | %.6f | %.6f | %.6f | %.6f | %.1e |" % (
                label, sname, g["matched"], g["ate_rmse"], g["ate_mean"], g["ate_median"], g["ate_max"], g["pairs"],
                g["rpe_rmse"], g["rpe_mean"], g["rpe_median"], g["rpe_max"], g["scale"], rel))
        else:
            print("%-30s %-38s matched %5d  ATE rmse %.6f  RPE rmse %.6f (%d pairs)  scale %.6f  max rel diff %.1e" % (
                label, sname, g["matched"], g["ate_rmse"], g["rpe_rmse"], g["pairs"], g["scale"], rel))
    print("largest relative difference roft vs numpy over %d evaluations: %.2e (tolerance %.0e)" % (len(rows), worst, rtol))
    for f in failures:
        print("MISMATCH: " + f)
    return 1 if failures else 0


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("gt", nargs="?")
    ap.add_argument("est", nargs="?")
    ap.add_argument("--align", default="se3", choices=["se3", "sim3", "scale", "none"])
    ap.add_argument("--origin", action="store_true")
    ap.add_argument("--n-to-align", type=int, default=-1)
    ap.add_argument("--delta", type=float, default=1.0)
    ap.add_argument("--delta-unit", default="f", choices=["f", "m"])
    ap.add_argument("--all-pairs", action="store_true")
    ap.add_argument("--pairs-from-reference", action="store_true")
    ap.add_argument("--t-max-diff", type=float, default=0.01)
    ap.add_argument("--t-offset", type=float, default=0.0)
    ap.add_argument("--compare", metavar="ROFT_EVAL")
    ap.add_argument("--data", default=os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "tests", "data"))
    ap.add_argument("--rtol", type=float, default=1e-9)
    ap.add_argument("--markdown", action="store_true")
    a = ap.parse_args()
    if a.compare:
        return compare(a.compare, a.data, a.rtol, a.markdown)
    if not a.gt or not a.est:
        ap.error("GT and EST are required (or --compare)")
    print(json.dumps(evaluate(a.gt, a.est, a.align, a.origin, a.delta, a.delta_unit, a.all_pairs, a.pairs_from_reference,
                              a.t_max_diff, a.t_offset, a.n_to_align)))
    return 0


if __name__ == "__main__":
    sys.exit(main())
