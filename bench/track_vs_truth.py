#!/usr/bin/python3
"""Feature tracks against the generator's ground truth: how far a tracker's tracks drift.

    /usr/bin/python3 bench/track_vs_truth.py SEQ_DIR FEATURES_CSV [FEATURES_CSV ...] [--json OUT]
                                             [--max-step-error PX]

SEQ_DIR is a roft_simulate folder written with `--depth on` (mav0/cam0, mav0/depth0,
mav0/state_groundtruth_estimate0); each FEATURES_CSV is roft_track's (or roft_vio's) feature message
(`timestamp_ns,id,u,v,x,y,vx,vy,track_count`). For every track, the 3D point is the first
observation's pixel back-projected with the rendered depth (tracks starting on a depth edge, where
the four neighbouring depths differ by > 2 %, are skipped); it is projected into every later frame
of the track with the ground-truth pose T_w_c = T_w_b(t) T_b_c and the cam0 radtan model of
cam0/sensor.yaml; a track is scored until the true point leaves the image (a tracker still reporting
it then follows something else: counted as scored_until_out_of_view; without this stop a point passing
near the camera plane projected to 1.9e5 px and set one run's gain to 0.000). Reported per file:

  * track error after n frames (n = 1, 2, 5, 10, 20): median and 90th percentile of |uv - π(T_c_w P)|
    in pixels (the drift a feature accumulates, which the estimator sees as reprojection error);
  * frame-to-frame displacement error: median |d - g| of the step d = uv_k - uv_{k-1} against the
    true step g, and the least-squares gain  k = Σ d·g / Σ g·g  (1 = unbiased magnitude; k > 1 means
    the tracker overestimates motion, which the estimator turns into a scale error);
  * the mean signed step error (a still bias, px per frame).

--max-step-error PX: exit status 1 if a file's median step error exceeds PX (for tests).
Independent of the C++ code (numpy only; the camera model is written out here), so it checks it.
"""
import json
import sys
from pathlib import Path

import numpy as np
from PIL import Image


def read_yaml_numbers(path, key):
    text = Path(path).read_text()
    i = text.index(key)
    j = text.index("[", i)
    k = text.index("]", j)
    return [float(v) for v in text[j + 1:k].replace("\n", " ").split(",") if v.strip()]


class Radtan:
    def __init__(self, sensor_yaml):
        self.fx, self.fy, self.cx, self.cy = read_yaml_numbers(sensor_yaml, "intrinsics:")
        self.k1, self.k2, self.p1, self.p2 = read_yaml_numbers(sensor_yaml, "distortion_coefficients:")
        T = np.array(read_yaml_numbers(sensor_yaml, "data:")).reshape(4, 4)
        self.T_b_c = T
        self.width, self.height = read_yaml_numbers(sensor_yaml, "resolution:")

    def distort(self, x, y):
        r2 = x * x + y * y
        radial = 1 + self.k1 * r2 + self.k2 * r2 * r2
        xd = x * radial + 2 * self.p1 * x * y + self.p2 * (r2 + 2 * x * x)
        yd = y * radial + self.p1 * (r2 + 2 * y * y) + 2 * self.p2 * x * y
        return xd, yd

    def project(self, P):  # P: [..., 3] in the camera frame -> pixels [..., 2]
        x, y = P[..., 0] / P[..., 2], P[..., 1] / P[..., 2]
        xd, yd = self.distort(x, y)
        return np.stack([self.fx * xd + self.cx, self.fy * yd + self.cy], axis=-1)

    def unproject(self, u, v):  # pixels -> normalized undistorted (Gauss-Newton on the distortion)
        xd, yd = (u - self.cx) / self.fx, (v - self.cy) / self.fy
        x, y = xd, yd
        for _ in range(30):
            ex, ey = self.distort(x, y)
            h = 1e-7
            jxx = (self.distort(x + h, y)[0] - ex) / h
            jxy = (self.distort(x, y + h)[0] - ex) / h
            jyx = (self.distort(x + h, y)[1] - ey) / h
            jyy = (self.distort(x, y + h)[1] - ey) / h
            det = jxx * jyy - jxy * jyx
            rx, ry = xd - ex, yd - ey
            x, y = x + (jyy * rx - jxy * ry) / det, y + (-jyx * rx + jxx * ry) / det
        return x, y


def quat_to_R(w, x, y, z):
    n = np.sqrt(w * w + x * x + y * y + z * z)
    w, x, y, z = w / n, x / n, y / n, z / n
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
                     [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
                     [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)]])


def load_groundtruth(mav0):
    poses = {}
    for line in open(mav0 / "state_groundtruth_estimate0" / "data.csv"):
        if line.startswith("#") or not line.strip():
            continue
        c = line.split(",")
        r = [int(c[0])] + [float(v) for v in c[1:8]]
        T = np.eye(4)
        T[:3, :3] = quat_to_R(r[4], r[5], r[6], r[7])
        T[:3, 3] = r[1:4]
        poses[int(r[0])] = T
    return poses


def load_depth(mav0, t_ns, cache={}):
    if t_ns not in cache:
        img = Image.open(mav0 / "depth0" / "data" / f"{t_ns}.png")
        cache[t_ns] = np.asarray(img, dtype=np.float64) / 1000.0
    return cache[t_ns]


def depth_at(depth, u, v):
    """Bilinear depth at (u, v); None on an edge (neighbours differ by > 2 %) or without depth."""
    x0, y0 = int(np.floor(u)), int(np.floor(v))
    if x0 < 0 or y0 < 0 or x0 + 1 >= depth.shape[1] or y0 + 1 >= depth.shape[0]:
        return None
    q = depth[y0:y0 + 2, x0:x0 + 2]
    if q.min() <= 0 or q.max() > 1.02 * q.min():
        return None
    fx, fy = u - x0, v - y0
    return (1 - fy) * ((1 - fx) * q[0, 0] + fx * q[0, 1]) + fy * ((1 - fx) * q[1, 0] + fx * q[1, 1])


def evaluate(seq_dir, features_csv):
    mav0 = Path(seq_dir) / "mav0"
    cam = Radtan(mav0 / "cam0" / "sensor.yaml")
    gt = load_groundtruth(mav0)
    tracks = {}
    with open(features_csv) as f:
        header = f.readline()
        if not header.startswith("timestamp_ns,id,u,v"):
            raise SystemExit(f"{features_csv}:1: expected the header timestamp_ns,id,u,v,..., got {header.strip()!r}")
        for n, line in enumerate(f, start=2):
            c = line.split(",")
            if len(c) < 4:
                raise SystemExit(f"{features_csv}:{n}: expected >= 4 comma-separated fields, got {len(c)}")
            tracks.setdefault(int(c[1]), []).append((int(c[0]), float(c[2]), float(c[3])))
    ages = [1, 2, 5, 10, 20]
    err_at = {a: [] for a in ages}
    step_err, d_dot_g, g_dot_g, step_signed = [], 0.0, 0.0, []
    used, skipped, outlived = 0, 0, 0
    for obs in tracks.values():
        obs.sort()
        t0, u0, v0 = obs[0]
        if t0 not in gt:
            raise SystemExit(f"{features_csv}: timestamp {t0} has no ground-truth pose in {mav0}")
        if not (mav0 / "depth0" / "data" / f"{t0}.png").exists():
            raise SystemExit(f"{mav0}/depth0/data/{t0}.png: missing (generate the sequence with --depth on)")
        z = depth_at(load_depth(mav0, t0), u0, v0)
        if z is None:
            skipped += 1
            continue
        used += 1
        x, y = cam.unproject(u0, v0)
        P_c0 = np.array([x * z, y * z, z, 1.0])
        P_w = gt[t0] @ cam.T_b_c @ P_c0
        prev_est, prev_true = np.array([u0, v0]), np.array([u0, v0])
        for age, (t, u, v) in enumerate(obs[1:], start=1):
            T_w_c = gt[t] @ cam.T_b_c
            P_c = np.linalg.solve(T_w_c, P_w)
            if P_c[2] <= 0:
                break
            true = cam.project(P_c[:3])
            if not (0 <= true[0] <= cam.width - 1 and 0 <= true[1] <= cam.height - 1):
                outlived += 1  # the true point has left the view: what the tracker follows now is not it
                break
            est = np.array([u, v])
            if age in err_at:
                err_at[age].append(np.linalg.norm(est - true))
            d, g = est - prev_est, true - prev_true
            step_err.append(np.linalg.norm(d - g))
            step_signed.append(d - g)
            d_dot_g += float(d @ g)
            g_dot_g += float(g @ g)
            prev_est, prev_true = est, true
    out = {"file": str(features_csv), "tracks": used, "skipped_on_depth_edges": skipped,
           "scored_until_out_of_view": outlived,
           "steps": len(step_err),
           "step_error_median_px": float(np.median(step_err)) if step_err else None,
           # (none where the truth did not move: a still camera's g is round-off, and the ratio meaningless)
           "step_gain": d_dot_g / g_dot_g if g_dot_g > 1e-6 * max(len(step_err), 1) else None,
           "step_bias_px": [float(v) for v in np.mean(step_signed, axis=0)] if step_signed else None}
    for a in ages:
        e = err_at[a]
        out[f"error_after_{a}_median_px"] = float(np.median(e)) if e else None
        out[f"error_after_{a}_p90_px"] = float(np.percentile(e, 90)) if e else None
        out[f"tracks_reaching_{a}"] = len(e)
    return out


def main(argv):
    args, json_out, max_step = [], None, None
    i = 1
    while i < len(argv):
        if argv[i] in ("--json", "--max-step-error") and i + 1 >= len(argv):
            raise SystemExit(f"{argv[i]} needs a value")
        if argv[i] == "--json":
            json_out = argv[i + 1]
            i += 2
        elif argv[i] == "--max-step-error":
            max_step = float(argv[i + 1])
            i += 2
        else:
            args.append(argv[i])
            i += 1
    if len(args) < 2:
        raise SystemExit(__doc__)
    results = [evaluate(args[0], f) for f in args[1:]]
    for r in results:
        if not r["steps"]:
            print(f"{r['file']}: no track with two observations")
            continue
        print(f"{r['file']}: {r['tracks']} tracks ({r['skipped_on_depth_edges']} on depth edges skipped), "
              f"{r['steps']} steps: step error median {r['step_error_median_px']:.3f} px, "
              + (f"gain {r['step_gain']:.4f}, " if r['step_gain'] is not None else "gain none (the truth did not move), ")
              + f"bias ({r['step_bias_px'][0]:+.4f}, {r['step_bias_px'][1]:+.4f}) px/frame")
        print("   error after n frames (median / p90 px, tracks): " + ", ".join(
            f"{a}: {r[f'error_after_{a}_median_px']:.2f}/{r[f'error_after_{a}_p90_px']:.2f} ({r[f'tracks_reaching_{a}']})"
            for a in [1, 2, 5, 10, 20] if r[f"tracks_reaching_{a}"]))
    if json_out:
        Path(json_out).write_text(json.dumps(results, indent=2) + "\n")
    if max_step is not None:
        bad = [r["file"] for r in results if r["step_error_median_px"] is None or r["step_error_median_px"] > max_step]
        if bad:
            raise SystemExit(f"median step error above {max_step} px (or no steps) in: {', '.join(bad)}")


if __name__ == "__main__":
    main(sys.argv)
