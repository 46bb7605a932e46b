#!/usr/bin/python3
"""The paper's experiment (Table 1, Fig. 3-9) on the generator's harsh-condition sequences.

    /usr/bin/python3 bench/experiment.py [--build build] [--data sim_data/exp] [--seeds 1,2,3]
        [--duration 20|full] [--sequences MH_05_difficult,V1_03_difficult,V2_03_difficult]
        [--presets normal,textureless,lighting,dark,aggressive] [--trackers raft,raft-paper,klt]
        [--report docs/results.md] [--figures docs/results] [--report-only] [--no-figures]
        [--umavi dark,lighting,textureless] [--umavi-duration 20] [--umavi-seeds 1,2,3] [--jobs N]
        [--reanchor depth|point] [--runs sim_data/exp_runs_REANCHOR]

For every seed, trajectory and preset it renders the sequence if it is missing (roft_simulate
--preset P --trajectory tests/data/euroc/groundtruth/SEQ.csv --seed S --duration D --depth on),
runs roft_vio with each tracker (raft: roft_vio's default RAFT tracker, the paper's with the anchored
refinement under noise-relative gates, long-flat tracks lost, KD-tree + F-RANSAC rejection, and frames
with less than 2 DN of contrast above the noise held; raft-nohold: the default before the hold, every frame tracked (--hold-contrast 0);
raft-flatkept: the default before the flat-track bound, flat tracks kept (--refine-max-flat -1);
raft-abs: raft-flatkept with the gates absolute (--refine-noise off), the default before 2026-12-21; raft-paper: the paper's RAFT tracker, RAFT-small
at scale 0.5 with 6 iterations and the KD-tree rejector; raft-refined: raft-paper with
flow::RefinedFlow, absolute gates; raft-smooth: raft-abs with --refine-smooth 1; raft-21: raft-flatkept
with 21x21 refinement patches; klt: VINS-Mono's KLT front end) with
examples/config/euroc_mono_imu.yaml, scores the tracks against the rendered ground truth
(bench/track_vs_truth.py), and writes the report: the table (mean RPE, ATE RMSE, Sim3 scale, resets
and failures per method), the tracker statistics, the run time per frame, and the figures of seed 1
(roft_compare). Runs already done (their folder has metrics.json or failed.txt) are reused, so the
experiment can be extended seed by seed; --report-only rewrites the report from what exists.
UMA-VI part (the paper's Fig. 7-9, made measurable): closed-loop random trajectories (roft_simulate
--random SEED --closed-loop) rendered with UMA-VI's cam2 profile under examples/scenarios/umavi_dark,
umavi_sunover (lighting) and umavi_textureless, run with examples/config/umavi_cam2_mono_imu.yaml;
reported: the estimate's end-point error after aligning its first pose to the ground truth (evo's
--align_origin), as a fraction of the path length over the same span — on a closed loop this is
how far the estimate ends from where it started, the paper's UMA-VI criterion — beside the
plain distance between the estimate's first and last positions.
--reanchor is passed to roft_vio (the estimator's re-anchoring rule, docs/estimator.md); each rule
has its own runs folder by default (sim_data/exp_runs_depth, sim_data/exp_runs_point).
Results depend on the machine only through floating-point round-off (one binary is deterministic).
"""
import argparse
import concurrent.futures
import hashlib
import json
import os
import subprocess
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))  # bench/track_vs_truth.py

ROOT = Path(__file__).resolve().parent.parent
TRACKERS = {
    "raft": ["--tracker", "raft"],  # roft_vio's default RAFT tracker
    # the default before the hold of information-free frames (docs/frontend.md section 10): every frame tracked
    "raft-nohold": ["--tracker", "raft", "--hold-contrast", "0"],
    # the default before the flat-track bound (2026-12-21, docs/frontend.md section 9): flat tracks kept
    "raft-flatkept": ["--tracker", "raft", "--refine-max-flat", "-1", "--hold-contrast", "0"],
    # the default before 2026-12-21: the refinement's gates absolute (docs/frontend.md section 8)
    "raft-abs": ["--tracker", "raft", "--refine-noise", "off", "--refine-max-flat", "-1", "--hold-contrast", "0"],
    "raft-paper": ["--tracker", "raft", "--refine", "off", "--rejector", "kdtree", "--hold-contrast", "0"],
    "raft-refined": ["--tracker", "raft", "--refine", "on", "--rejector", "kdtree", "--refine-noise", "off", "--hold-contrast", "0"],
    # raft-abs with the refinement on sigma 1 px smoothed images (docs/frontend.md section 7)
    "raft-smooth": ["--tracker", "raft", "--refine-smooth", "1", "--refine-noise", "off", "--refine-max-flat", "-1",
                    "--hold-contrast", "0"],
    # raft-flatkept with KLT's 21x21 patches
    "raft-21": ["--tracker", "raft", "--refine-noise", "on", "--refine-window", "10", "--refine-max-flat", "-1",
                "--hold-contrast", "0"],
    # the default before 2026-12-24: the anchor patches only translated (flow::PatchWarp, docs/frontend.md section 11)
    "raft-translation": ["--tracker", "raft", "--refine-warp", "translation"],
    # the default's affine anchors updated in every frame (no F test)
    "raft-affine-always": ["--tracker", "raft", "--refine-warp", "affine", "--refine-warp-f", "0"],
    "raft-similarity": ["--tracker", "raft", "--refine-warp", "similarity"],
    # the default with the part of a patch inside the images used near the border, if at least half
    # (flow::RefineParams::min_inside_fraction, docs/frontend.md section 12; the default refines whole patches only)
    "raft-border": ["--tracker", "raft", "--refine-inside", "0.5"],
    # the default with the veto's kept points keeping their anchors (AnchorParams::veto_keeps_anchor, docs/frontend.md section 13)
    "raft-vetokeep": ["--tracker", "raft", "--refine-veto-anchor", "keep"],
    # the default tracking only the images the estimator is given (10 of 20 Hz; pipeline::OdometryParams::
    # track_every_image, docs/frontend.md section 14): RAFT's flow spans the skipped image
    "raft-published": ["--tracker", "raft", "--track", "published"],
    # the default with the refinement's patch grown with the frame's noise (RefineParams::window_noise_ref_dn
    # 2.75 DN, docs/frontend.md section 15), and the same for the frame-to-frame step only, the anchors 11x11
    "raft-grown": ["--tracker", "raft", "--refine-window-noise", "2.75"],
    "raft-grownstep": ["--tracker", "raft", "--refine-window-noise", "2.75", "--refine-anchor-window", "fixed"],
    # the default keeping the points no alignment accepts (their flow's estimate), as KLT keeps its tracks
    "raft-nodrop": ["--tracker", "raft", "--refine", "anchor"],
    "klt": ["--tracker", "klt"],
}
LABELS = {"raft": "RAFT (roft)", "raft-nohold": "RAFT (roft), every frame tracked", "raft-flatkept": "RAFT (roft), flat tracks kept",
          "raft-abs": "RAFT (roft), absolute gates", "raft-paper": "RAFT (paper)",
          "raft-refined": "RAFT refined", "raft-smooth": "RAFT (roft), smoothed", "raft-21": "RAFT (roft), 21x21",
          "raft-translation": "RAFT (roft), translated anchors", "raft-affine-always": "RAFT (roft), affine anchors, no F test",
          "raft-similarity": "RAFT (roft), similarity anchors", "raft-border": "RAFT (roft), border patches", "raft-vetokeep": "RAFT (roft), veto keeps anchors",
          "raft-published": "RAFT (roft), published images only", "raft-grown": "RAFT (roft), grown patches",
          "raft-grownstep": "RAFT (roft), grown step patches", "raft-nodrop": "RAFT (roft), no drop", "klt": "KLT"}

# What each tracker is, for the report's header (only the trackers of a run are described).
DESCRIPTIONS = {
    "raft": "`roft_vio --tracker raft`, the default: RAFT (paper) with `flow::AnchoredFlow` (sub-pixel alignment "
            "frame to frame and against each track's first patch, affine-warped where an F test says the warp fits "
            "it better; a point neither accepts is lost; gates relative to each frame's estimated noise; tracks lost "
            "after 3 flat frames; frames with less than 2 DN of contrast above the noise held) and the KD-tree then "
            "fundamental-matrix RANSAC rejectors (`docs/frontend.md` sections 6-14)",
    "raft-nohold": "the default with every frame tracked (`--hold-contrast 0`)",
    "raft-flatkept": "the default with flat tracks kept (`--refine-max-flat -1`, `--hold-contrast 0`)",
    "raft-abs": "the default before 2026-12-21 (`--refine-noise off`: the alignments' NCC and convergence gates in "
                "absolute units)",
    "raft-paper": "RAFT-small at input scale 0.5, 6 iterations, warm start, KD-tree motion rejector (the paper's "
                  "Algorithm 1; `--refine off --rejector kdtree --hold-contrast 0`)",
    "raft-refined": "RAFT (paper) with `flow::RefinedFlow` (sub-pixel photometric refinement with gain/offset; "
                    "absolute gates)",
    "raft-smooth": "the absolute-gates tracker with `--refine-smooth 1` (both images Gaussian-smoothed, sigma 1 px, "
                   "before the alignments)",
    "raft-21": "the default with `--refine-window 10` (KLT's window size for the alignments)",
    "raft-translation": "the default before 2026-12-24 (`--refine-warp translation`: the first patch only moved)",
    "raft-affine-always": "the default's affine anchors updated in every frame (`--refine-warp-f 0`: no F test)",
    "raft-similarity": "the default with similarity-warped anchors (`--refine-warp similarity`)",
    "raft-border": "the default with `--refine-inside 0.5` (near the border the part of a patch inside the image is "
                   "aligned, if at least half; the default aligns whole patches only)",
    "raft-vetokeep": "the default with the veto's kept points keeping their anchors (`--refine-veto-anchor keep`)",
    "raft-published": "the default tracking only the images handed to the estimator (`--track published`: 10 of "
                      "20 Hz, the flow spanning the skipped image; its tracker statistics are over frames 0.1 s apart)",
    "raft-grown": "the default with the alignments' patch grown with the frame's noise, side 11 px x noise / "
                  "2.75 DN up to 21 (`--refine-window-noise 2.75`)",
    "raft-grownstep": "raft-grown with only the frame-to-frame step's patch grown, the anchor patches 11x11 "
                      "(`--refine-anchor-window fixed`)",
    "raft-nodrop": "the default keeping a point neither alignment accepts, at the flow's estimate (`--refine anchor`)",
    "klt": "VINS-Mono's front end with VINS-Mono's parameters (CLAHE, 21x21 pyramidal LK, fundamental-matrix RANSAC)",
}
assert set(DESCRIPTIONS) == set(TRACKERS) == set(LABELS), "every tracker needs a label and a description"


def sh(cmd, log):
    with open(log, "w") as f:
        return subprocess.run([str(c) for c in cmd], stdout=f, stderr=subprocess.STDOUT).returncode


def rendered_seconds(seq_dir):
    """The duration a rendered sequence covers (its mav0/sim.json), or None."""
    sim = Path(seq_dir) / "mav0" / "sim.json"
    if not sim.exists():
        return None
    d = json.loads(sim.read_text())
    return float(d["end_s"]) - float(d["start_s"])


def trajectory_seconds(seq):
    """The span of tests/data/euroc/groundtruth/SEQ.csv (s): what `--duration full` renders."""
    t = [int(line.split(",", 1)[0]) for line in open(ROOT / "tests" / "data" / "euroc" / "groundtruth" / f"{seq}.csv")
         if line.strip() and not line.startswith("#")]
    return 1e-9 * (t[-1] - t[0])


def check_duration(seq_dir, wanted, seq=None):
    have = rendered_seconds(seq_dir)
    if have is not None and wanted == "full":  # the whole trajectory, less at most a frame period at its end
        if seq is not None and have < trajectory_seconds(seq) - 0.1:
            raise SystemExit(f"{seq_dir}: rendered for {have:g} s, but --duration full asks for the whole "
                             f"{trajectory_seconds(seq):g} s (use another --data/--runs folder)")
        return
    if have is not None and abs(have - float(wanted)) > 1e-6:
        raise SystemExit(f"{seq_dir}: rendered for {have:g} s, but --duration / --umavi-duration asks for {wanted} s "
                         "(use another --data/--runs folder, or the same duration)")


def generate(args, seed, seq, preset):
    out = Path(args.data) / f"s{seed}" / f"{seq}_{preset}"
    if (out / "done").exists():
        check_duration(out, args.duration, seq)
        return out
    out.mkdir(parents=True, exist_ok=True)
    gt = ROOT / "tests" / "data" / "euroc" / "groundtruth" / f"{seq}.csv"
    t = time.time()
    span = [] if args.duration == "full" else ["--duration", args.duration]
    rc = sh([Path(args.build) / "examples" / "roft_simulate", "--preset", preset, "--trajectory", gt, "--seed", seed,
             *span, "--depth", "on", "--out", out], out / "simulate.log")
    if rc != 0:
        raise SystemExit(f"roft_simulate failed for {out} (see {out / 'simulate.log'})")
    (out / "done").write_text(f"{time.time() - t:.1f} s\n")
    return out


def run_vio(args, seq_dir, run_dir, tracker, config, extra=()):
    """roft_vio on seq_dir into run_dir (skipped when done); False (and failed.txt) when it failed."""
    if (run_dir / "metrics.json").exists():
        return True
    if (run_dir / "failed.txt").exists():
        return False
    run_dir.mkdir(parents=True, exist_ok=True)
    cmd = [Path(args.build) / "examples" / "roft_vio", "--dataset", seq_dir, "--config",
           ROOT / "examples" / "config" / config, "--out", run_dir, "--reanchor", args.reanchor,
           *extra] + TRACKERS[tracker]
    t = time.time()
    rc = sh(cmd, run_dir / "roft_vio.log")
    if rc != 0 or not (run_dir / "metrics.json").exists():
        (run_dir / "failed.txt").write_text(f"roft_vio exit status {rc} after {time.time() - t:.0f} s; see roft_vio.log\n")
        return False
    return True


def run_tracker(args, seq_dir, run_dir, tracker):
    if (run_dir / "metrics.json").exists() or (run_dir / "failed.txt").exists():
        return
    if not run_vio(args, seq_dir, run_dir, tracker, "euroc_mono_imu.yaml", ["--features"]):
        return
    rc = sh(["/usr/bin/python3", ROOT / "bench" / "track_vs_truth.py", seq_dir, run_dir / "features.csv", "--json",
             run_dir / "track.json"], run_dir / "track_vs_truth.log")
    if rc != 0:
        raise SystemExit(f"track_vs_truth failed on {run_dir} (see track_vs_truth.log)")
    # features.csv is kept (about 7 MB a run, outside git): `roft_vio --replay` reruns the estimator alone on it.


UMAVI_SCENARIOS = {"dark": "umavi_dark", "lighting": "umavi_sunover", "textureless": "umavi_textureless"}


def generate_umavi(args, seed, preset):
    out = Path(args.data) / f"umavi_s{seed}" / preset
    scenario = ROOT / "examples" / "scenarios" / f"{UMAVI_SCENARIOS[preset]}.json"
    stamp = "scenario sha256 " + hashlib.sha256(scenario.read_bytes()).hexdigest() + "\n"
    if (out / "done").exists():
        if (out / "done").read_text() != stamp:
            raise SystemExit(f"{out} was rendered from another version of {scenario.name} (its 'done' file does not "
                             f"hold this one's sha256); move it (and its runs) aside to render it again")
        check_duration(out, args.umavi_duration)
        return out
    out.mkdir(parents=True, exist_ok=True)
    rc = sh([Path(args.build) / "examples" / "roft_simulate", "--scenario", scenario, "--random", seed, "--closed-loop",
             "--seed", seed, "--duration", args.umavi_duration, "--out", out], out / "simulate.log")
    if rc != 0:
        raise SystemExit(f"roft_simulate failed for {out} (see {out / 'simulate.log'})")
    (out / "done").write_text(stamp)
    return out


def config_value(config, key):
    """A top-level scalar of a committed config (examples/config/CONFIG), as text; None if absent."""
    for line in (ROOT / "examples" / "config" / config).read_text().splitlines():
        if line.startswith(key + ":"):
            return line.split(":", 1)[1].split("#", 1)[0].strip()
    return None


def config_summary(config):
    """The estimator settings the report's numbers depend on beyond VINS-Mono's (docs/estimator.md)."""
    return (f"`max_num_iterations` {config_value(config, 'max_num_iterations')}, `max_solver_time` "
            f"{config_value(config, 'max_solver_time')} s, `init_max_scale_rel_std` "
            f"{config_value(config, 'init_max_scale_rel_std')}")


def read_tum(path):
    rows = []
    for line in open(path):
        if line.strip() and not line.startswith("#"):
            rows.append([float(v) for v in line.split()])
    return rows


def initializations_s(events_path):
    """Times (s) of the estimator's initializations in a run's events.txt (lines 'T_NS (T s) initialized: ...');
    None if the file is missing."""
    if not Path(events_path).exists():
        return None
    out = []
    for line in Path(events_path).read_text().splitlines():
        parts = line.split(") ", 1)
        if len(parts) == 2 and parts[1].startswith("initialized:"):
            out.append(int(line.split()[0]) * 1e-9)
    return out


def loop_closure_error(seq_dir, tum_path, events_path):
    """End-point error after origin alignment / path length, the estimate's end-to-start distance, and the
    ATE (SE3), over the trajectory's last continuous segment: a reset re-initializes the estimator in a new
    world frame (a jump in trajectory.tum), so the segment starts at the last initialization."""
    import numpy as np
    from evo_reference import umeyama  # the project's evo re-implementation (evo's umeyama_alignment)
    from track_vs_truth import load_groundtruth, quat_to_R  # the same ground-truth reading as the track scores
    est = np.array(read_tum(tum_path))
    inits = initializations_s(events_path)
    if inits is None:
        print(f"experiment: warning: {events_path} missing: the whole trajectory is taken as one segment", flush=True)
    # The last segment that published at least two poses (a last initialization may have reset at once).
    for t0 in reversed(inits or []):
        seg = est[est[:, 0] >= t0 - 1e-6]
        if len(seg) >= 2:
            est = seg
            break
    if len(est) < 2:
        return None
    gt = load_groundtruth(Path(seq_dir) / "mav0")  # t_ns -> T_w_b
    t_ns = sorted(gt)
    t = np.array(t_ns) * 1e-9
    p = np.array([gt[k][:3, 3] for k in t_ns])
    i0 = int(np.argmin(abs(t - est[0, 0])))
    i1 = int(np.argmin(abs(t - est[-1, 0])))
    R_est0 = quat_to_R(est[0, 7], est[0, 4], est[0, 5], est[0, 6])
    R = gt[t_ns[i0]][:3, :3] @ R_est0.T  # origin alignment: the estimate's first pose onto the ground truth's
    p_end = p[i0] + R @ (est[-1, 1:4] - est[0, 1:4])
    path = float(np.sum(np.linalg.norm(np.diff(p[i0:i1 + 1], axis=0), axis=1)))
    # ATE (SE3, Umeyama without scale, as evo_ape -a) of the segment's positions, nearest ground truth.
    X = est[:, 1:4]
    Y = p[[int(np.argmin(abs(t - ti))) for ti in est[:, 0]]]
    try:
        Ra, ta, _ = umeyama(X.T, Y.T, False)
        ate = float(np.sqrt(np.mean(np.sum((X @ Ra.T + ta - Y) ** 2, axis=1))))
    except ValueError:  # collinear positions (a 2-pose segment): no alignment
        ate = float("nan")
    return {"end_error_m": float(np.linalg.norm(p_end - p[i1])), "path_m": path,
            "end_error_ratio": float(np.linalg.norm(p_end - p[i1]) / path) if path > 0 else None,
            "est_end_to_start_m": float(np.linalg.norm(est[-1, 1:4] - est[0, 1:4])),
            "gt_end_to_start_m": float(np.linalg.norm(p[i1] - p[i0])), "t_init_s": float(est[0, 0] - t[0]),
            "ate_rmse": ate}


def run_umavi(args, seed, preset):
    seq_dir = generate_umavi(args, seed, preset)
    for t in args.trackers:
        t0 = time.time()
        run_vio(args, seq_dir, Path(args.runs) / f"umavi_s{seed}" / preset / t, t, "umavi_cam2_mono_imu.yaml", ["--features"])
        print(f"experiment: UMA-VI seed {seed} {preset} {t}: {time.time() - t0:.0f} s", flush=True)


def real_tracker_stats(args):
    """Both trackers on the real EuRoC excerpts (bench/tracker_eval --sections seq,temporal: V1_01 end to end,
    MH_01's consecutive frames against the ground-truth epipolar geometry, as recorded and with gain jumps);
    run once (single-threaded, about 3 min), its markdown kept in RUNS/tracker_eval_real.md."""
    out = Path(args.runs) / "tracker_eval_real.md"
    if not out.exists() and not args.report_only:
        exe = Path(args.build) / "bench" / "tracker_eval"
        env = dict(os.environ, OMP_NUM_THREADS="1")
        r = subprocess.run([str(exe), str(ROOT / "tests" / "data" / "euroc"), "--sections", "seq,temporal"],
                           capture_output=True, text=True, env=env)
        if r.returncode != 0:
            raise SystemExit(f"{exe} failed ({r.returncode}): {r.stderr.strip()[-500:]}")
        out.write_text(r.stdout)
    return out.read_text() if out.exists() else None


def umavi_report(args, L):
    L.append("## UMA-VI profile, closed loops (the paper's Fig. 7-9)\n")
    spans = sorted({rendered_seconds(Path(args.data) / f"umavi_s{s}" / p) for s in args.umavi_seeds for p in args.umavi} - {None})
    L.append(f"Random closed-loop trajectories ({', '.join(f'{v:g}' for v in spans) or args.umavi_duration} s, "
             "`roft_simulate --random SEED --closed-loop`) "
             "with UMA-VI's cam2 (`examples/config/umavi_cam2_mono_imu.yaml`, with which the estimator runs) and a "
             "MEMS IMU simulated with EuRoC's Kalibr densities (the scenarios' `imu` block; `docs/simulator.md`). "
             "End error: the estimate's last "
             "position after aligning its first pose to the ground truth (evo's `--align_origin`), over the path "
             "length of the same span; the estimate's own end-to-start distance and the ground truth's over the "
             "same span (not zero: the estimate starts at initialization) beside it; ATE after SE3 alignment. "
             "All over the trajectory's last continuous segment: after a reset (failure detection, e.g. an "
             "implausible accelerometer bias after a wrong-scale initialization) the estimator re-initializes in a "
             "new world frame, a jump in trajectory.tum, so the segment starts at the last initialization "
             "(\"segment from\"; the resets column counts them).\n")
    L.append("| preset | seed | tracker | end error / path | end error [m] | path [m] | est. end-to-start [m] "
             "(truth) | ATE RMSE [m] | segment from [s] | resets |")
    L.append("|---|---|---|---|---|---|---|---|---|---|")
    for preset in args.umavi:
        for seed in args.umavi_seeds:
            seq_dir = Path(args.data) / f"umavi_s{seed}" / preset
            for t in args.trackers:
                run_dir = Path(args.runs) / f"umavi_s{seed}" / preset / t
                if (run_dir / "failed.txt").exists():
                    L.append(f"| {preset} | {seed} | {LABELS[t]} | **failed** (never initialized) | | | | | | |")
                    continue
                if not (run_dir / "metrics.json").exists():
                    continue
                m = json.loads((run_dir / "metrics.json").read_text())
                e = loop_closure_error(seq_dir, run_dir / "trajectory.tum", run_dir / "events.txt")
                resets = m.get("resets", 0)
                if e is None or e["end_error_ratio"] is None:
                    L.append(f"| {preset} | {seed} | {LABELS[t]} | **no segment** (fewer than 2 poses or no path) "
                             f"| | | | | | {resets or ''} |")
                    continue
                L.append(f"| {preset} | {seed} | {LABELS[t]} | {100 * e['end_error_ratio']:.2f} % | "
                         f"{e['end_error_m']:.3f} | {e['path_m']:.1f} | {e['est_end_to_start_m']:.3f} "
                         f"({e['gt_end_to_start_m']:.3f}) | {e['ate_rmse']:.3f} | {e['t_init_s']:.1f} | "
                         f"{resets or ''} |")
    L.append("")


def load_run(run_dir):
    r = {"failed": (run_dir / "failed.txt").exists()}
    if (run_dir / "metrics.json").exists():
        r.update(json.loads((run_dir / "metrics.json").read_text()))
        if "track" in r:  # roft_vio's --track mode ("all" or "published"); "track" below is the scoring
            r["track_mode"] = r.pop("track")
    if (run_dir / "track.json").exists():
        r["track"] = json.loads((run_dir / "track.json").read_text())[0]
    frames = run_dir / "frames.csv"
    if frames.exists():
        rows = [l.split(",") for l in frames.read_text().splitlines()[1:] if l]
        # per tracked image (frames.csv's 13th column, tracked, since 2026-12-24; before, every image was)
        tracked = [c for c in rows if len(c) < 13 or c[12].strip() != "0"]
        r["features_per_frame"] = sum(int(c[1]) for c in tracked) / max(1, len(tracked))
        inits = initializations_s(run_dir / "events.txt")
        if rows and inits:  # the first initialization, seconds after the first image
            r["first_init_s"] = inits[0] - int(rows[0][0]) * 1e-9
    return r if (r["failed"] or "ate_rmse" in r) else None


def mean(v):
    v = [x for x in v if x is not None]
    return sum(v) / len(v) if v else None


def std(v):
    """The sample standard deviation (n - 1) of the values that are not None; None for fewer than two."""
    v = [x for x in v if x is not None]
    if len(v) < 2:
        return None
    m = sum(v) / len(v)
    return (sum((x - m) ** 2 for x in v) / (len(v) - 1)) ** 0.5


RUNS_CSV_COLUMNS = [
    "seed", "sequence", "preset", "tracker", "failed", "ate_rmse_m", "rpe_mean_m", "sim3_scale", "resets",
    "first_init_s", "features_per_frame", "step_error_median_px", "step_gain", "error_after_10_median_px",
    "error_after_10_p90_px", "error_after_20_median_px", "error_after_20_p90_px", "track_ms", "estimate_ms"]


def write_runs_csv(path, rows):
    """Every run's small metrics, one line each (the numbers of the report's tables come from these): from the
    run's metrics.json (roft_vio), track.json (bench/track_vs_truth.py) and frames.csv; empty where absent."""
    def cell(v):
        if v is None:
            return ""
        if isinstance(v, bool):
            return "1" if v else "0"
        return f"{v:.6g}" if isinstance(v, float) else str(v)
    lines = [",".join(RUNS_CSV_COLUMNS)]
    for seed, seq, preset, t, r in rows:
        tr = r.get("track", {})
        vals = [seed, seq, preset, t, r["failed"], r.get("ate_rmse"), r.get("rpe_mean"), r.get("sim3_scale"),
                r.get("resets"), r.get("first_init_s"), r.get("features_per_frame"), tr.get("step_error_median_px"),
                tr.get("step_gain"), tr.get("error_after_10_median_px"), tr.get("error_after_10_p90_px"),
                tr.get("error_after_20_median_px"), tr.get("error_after_20_p90_px"), r.get("track_ms"),
                r.get("estimate_ms")]
        lines.append(",".join(cell(v) for v in vals))
    Path(path).parent.mkdir(parents=True, exist_ok=True)
    Path(path).write_text("\n".join(lines) + "\n")


def fmt(v, spec):
    return "—" if v is None else format(v, spec)


# The seeds the default tracker's settings were chosen on (docs/frontend.md: each choice on seed-1 runs);
# seeds 2 and 3 were never used for a choice: the report counts them apart.
TUNING_SEEDS = {1}


def head_to_head(csv_rows, a, b, presets):
    """(seed, sequence, preset, a_wins, ate_a, ate_b) for every run of tracker a with a run of b on the same
    sequence: a wins when its ATE is <= b's, or b failed (never initialized) and a did not."""
    by = {(s, q, p, t): r for s, q, p, t, r in csv_rows}
    out = []
    for (s, q, p, t), r in sorted(by.items()):
        if t != a or p not in presets or (s, q, p, b) not in by:
            continue
        o = by[(s, q, p, b)]
        ea = None if r["failed"] else r.get("ate_rmse")
        eb = None if o["failed"] else o.get("ate_rmse")
        out.append((s, q, p, ea is not None and (eb is None or ea <= eb), ea, eb))
    return out


def goals_section(args, csv_rows, per_preset):
    """Issue 19's goals 1 and 4 counted from the runs (the same rows as runs.csv), or [] without raft and klt."""
    if "raft" not in args.trackers or "klt" not in args.trackers:
        return []
    harsh = [p for p in args.presets if p != "textureless"]
    L = ["## The default RAFT tracker against KLT, counted from `runs.csv`\n"]
    L.append(f"Seed{'s' if len(TUNING_SEEDS) > 1 else ''} {', '.join(map(str, sorted(TUNING_SEEDS)))}: the "
             "sequences the default's settings were chosen on; the other seeds are held out (never used for a "
             "choice). A run wins when its ATE RMSE is <= the other's, or the other never initialized.\n")
    vs_klt = {a: head_to_head(csv_rows, a, "klt", harsh) for a in args.trackers if a != "klt"}
    for a, h in vs_klt.items():
        if not h:
            continue
        held = [x for x in h if x[0] not in TUNING_SEEDS]
        per = ", ".join(f"{p} {sum(x[3] for x in h if x[2] == p)} of {sum(1 for x in h if x[2] == p)}" for p in harsh)
        L.append(f"- **{LABELS[a]}**: ATE <= KLT's on **{sum(x[3] for x in h)} of {len(h)}** non-textureless runs "
                 f"({per}); held out: **{sum(x[3] for x in held)} of {len(held)}**.")
    h = vs_klt["raft"]
    lost = [x for x in h if not x[3]]
    if lost:
        L.append("- Runs where " + LABELS["raft"] + " is behind KLT (ATE RMSE, m): " + "; ".join(
            f"{q[:5]} {p} s{s} {fmt(ea, '.4f') if ea is not None else 'failed'} against {fmt(eb, '.4f')}"
            for s, q, p, _, ea, eb in lost) + ".")
    for p in [q for q in ("lighting", "dark") if q in harsh]:
        cmp = []
        for q in args.sequences:
            ma = mean([x[4] for x in h if x[1] == q and x[2] == p])
            mb = mean([x[5] for x in h if x[1] == q and x[2] == p])
            if ma is not None and mb is not None:
                cmp.append((q, ma, mb))
        if cmp:
            L.append(f"- {p}, the trajectories' mean ATE: better than KLT's on **{sum(ma < mb for _, ma, mb in cmp)} of "
                     f"{len(cmp)}** (" + "; ".join(f"{q[:5]} {ma:.4f} against {mb:.4f}" for q, ma, mb in cmp) + ").")
    if "textureless" in args.presets:
        for t in ("raft", "klt"):
            rs = [r for _, _, p, tt, r in csv_rows if p == "textureless" and tt == t]
            if rs:
                ok = [r for r in rs if not r["failed"]]
                L.append(f"- textureless, {LABELS[t]}: initialized on {len(ok)} of {len(rs)}, "
                         f"{sum(r.get('resets', 0) for r in ok)} reset(s), mean ATE "
                         f"{fmt(mean([r['ate_rmse'] for r in ok]), '.4f')} m.")
    keys = ["error_after_10_median_px", "error_after_10_p90_px", "error_after_20_median_px", "error_after_20_p90_px"]
    drift = []
    for p in harsh:
        tr = {t: [r["track"] for r in per_preset.get((p, t), []) if "track" in r] for t in ("raft", "klt")}
        if not tr["raft"] or not tr["klt"]:
            continue
        m = {t: [mean([x.get(k) for x in tr[t]]) for k in keys] for t in tr}
        under = all(a is not None and b is not None and a <= b for a, b in zip(m["raft"], m["klt"]))
        drift.append(f"{p} {'under' if under else '**not under**'} ({fmt(m['raft'][2], '.2f')} ({fmt(m['raft'][3], '.2f')}) "
                     f"against {fmt(m['klt'][2], '.2f')} ({fmt(m['klt'][3], '.2f')}) px after 20 frames)")
    if drift:
        L.append("- Track error after 10 and 20 frames against the rendered truth (median and p90), against KLT's: "
                 + "; ".join(drift) + ".")
    L.append("")
    return L


def figures(args, seed, seq, preset, runs_root, umavi=False):
    name = f"umavi_{preset}" if umavi else f"{seq}_{preset}"
    out = Path(args.figures) / name
    run_dir = runs_root / f"umavi_s{seed}" / preset if umavi else runs_root / f"s{seed}" / f"{seq}_{preset}"
    seq_dir = Path(args.data) / (f"umavi_s{seed}/{preset}" if umavi else f"s{seed}/{seq}_{preset}")
    ests, newest = [], 0.0
    for t in args.trackers:
        tum = run_dir / t / "trajectory.tum"
        if tum.exists() and (tum.parent / "metrics.json").exists():
            ests += ["--est", f"{LABELS[t]}={tum}"]
            newest = max(newest, tum.stat().st_mtime)
    if not ests:
        return None
    if all((out / f).exists() and (out / f).stat().st_mtime >= newest for f in ("rpe_box.png", "rpe_over_time.png")):
        return out  # drawn from these runs already
    gt = seq_dir / "mav0" / "state_groundtruth_estimate0" / "data.csv"
    title = f"UMA-VI profile {preset}" if umavi else f"{seq[:5]} {preset}"
    sh([Path(args.build) / "examples" / "roft_compare", gt, *ests, "--out", out, "--title", title],
       Path(args.runs) / f"compare_{name}.log")
    for f in ["ate_over_time.png"]:  # keep the committed figures few
        (out / f).unlink(missing_ok=True)
    return out


def report(args):
    runs_root = Path(args.runs)
    table, per_preset, times, csv_rows = [], {}, {t: [] for t in args.trackers}, []
    seeds_done = set()
    for seq in args.sequences:
        for preset in args.presets:
            row = {"seq": seq, "preset": preset, "by": {}}
            for t in args.trackers:
                runs = []
                for seed in args.seeds:
                    r = load_run(runs_root / f"s{seed}" / f"{seq}_{preset}" / t)
                    if r is not None:
                        runs.append(r)
                        csv_rows.append((seed, seq, preset, t, r))
                        seeds_done.add(seed)
                ok = [r for r in runs if not r["failed"]]
                row["by"][t] = {
                    "n": len(runs), "failed": len(runs) - len(ok),
                    "rpe": mean([r["rpe_mean"] for r in ok]), "ate": mean([r["ate_rmse"] for r in ok]),
                    "ate_all": [r["ate_rmse"] for r in ok],
                    "scale": mean([r["sim3_scale"] for r in ok]),
                    "resets": sum(r.get("resets", 0) for r in ok),
                }
                agg = per_preset.setdefault((preset, t), [])
                agg += ok
                times[t] += [r["track_ms"] for r in ok]
            table.append(row)
    csv_rows.sort(key=lambda x: (x[0], x[1], x[2], x[3]))
    write_runs_csv(Path(args.figures) / "runs.csv", csv_rows)
    spans = sorted({rendered_seconds(Path(args.data) / f"s{s}" / f"{q}_{p}") for s in args.seeds
                    for q in args.sequences for p in args.presets} - {None})
    L = []
    L.append("# Results: the paper's experiment on the generator's sequences\n")
    L.append(f"Generated by `/usr/bin/python3 bench/experiment.py` ({time.strftime('%Y-%m-%d')}): "
             f"{len(args.sequences)} trajectories x {len(args.presets)} presets, seeds "
             f"{', '.join(str(s) for s in sorted(seeds_done)) or '(none yet)'}, the first "
             f"{', '.join(f'{v:g}' for v in spans) or args.duration} s of each "
             "trajectory rendered by `roft_simulate` (752x480 at 20 Hz, IMU 200 Hz with EuRoC's noise; "
             f"`docs/simulator.md`), `roft_vio --reanchor {args.reanchor}` with `examples/config/euroc_mono_imu.yaml` "
             f"(10 Hz to the estimator; {config_summary('euroc_mono_imu.yaml')}), "
             "evaluated as evo does (`evo_ape euroc GT EST -a`, `evo_rpe euroc GT EST -a --delta 1 --delta_unit f`, "
             "translation, metres). Trackers: " + "; ".join(f"**{LABELS[t]}** = {DESCRIPTIONS[t]}" for t in args.trackers)
             + ". Means over seeds; "
             "a failure is a run whose estimator never initialized.\n")
    findings = Path(args.report).with_name(Path(args.report).stem + "_findings.md")  # results.md: results_findings.md
    if findings.exists():  # the hand-written reading of the numbers below, kept beside the report
        L.append(findings.read_text().rstrip() + "\n")
    L += goals_section(args, csv_rows, per_preset)
    L.append("## Table 1: mean RPE [m] / ATE RMSE [m] (Sim3 scale), resets\n")
    if len(seeds_done) > 1:
        L.append("Means over the seeds that ran; in brackets the ATE RMSE of each seed that did not fail, in seed "
                 "order, and their sample standard deviation. The last column is the ratio of the mean ATEs. Every "
                 f"run's numbers: [`{os.path.relpath(Path(args.figures) / 'runs.csv', Path(args.report).parent)}`]"
                 f"({os.path.relpath(Path(args.figures) / 'runs.csv', Path(args.report).parent)}).\n")
    head = "| sequence | preset | " + " | ".join(LABELS[t] for t in args.trackers) + " | ATE KLT / RAFT |"
    L.append(head)
    L.append("|" + "---|" * (3 + len(args.trackers)))
    for row in table:
        cells = []
        for t in args.trackers:
            b = row["by"][t]
            if b["n"] == 0:
                cells.append("not run")
                continue
            c = f"{fmt(b['rpe'], '.4f')} / {fmt(b['ate'], '.4f')} ({fmt(b['scale'], '.3f')})"
            if len(b["ate_all"]) > 1:  # the ATE of each seed, in seed order, and their standard deviation
                c += (" [" + " / ".join(f"{a:.4f}" for a in b["ate_all"]) + f"; std {fmt(std(b['ate_all']), '.4f')}]")
            if b["resets"]:
                c += f", {b['resets']} reset(s)"
            if b["failed"]:
                c += f", **{b['failed']} of {b['n']} failed**"
            cells.append(c)
        k, r = row["by"].get("klt", {}).get("ate"), row["by"].get("raft", {}).get("ate")
        ratio = fmt(k / r, ".2f") if k and r else "—"
        L.append(f"| {row['seq'][:5]} | {row['preset']} | " + " | ".join(cells) + f" | {ratio} |")
    L.append("")
    L.append("## Per preset, over the trajectories: ATE RMSE [m] (mean), tracker statistics\n")
    L.append("Track errors are against the rendered ground truth (`bench/track_vs_truth.py`: the first "
             "observation back-projected with the rendered depth, projected along the true poses): the "
             "frame-to-frame step error and the error a track has accumulated after 10 and 20 frames (medians, p90 in "
             "brackets; means over the runs), the "
             "step gain (1 = unbiased motion magnitude).\n")
    L.append("| preset | tracker | runs | ATE RMSE | mean RPE | features/frame | step error [px] | error after 10 "
             "frames [px] (p90) | after 20 frames (p90) | step gain | track ms/frame |")
    L.append("|---|---|---|---|---|---|---|---|---|---|---|")
    for preset in args.presets:
        for t in args.trackers:
            rs = per_preset.get((preset, t), [])
            tr = [r["track"] for r in rs if "track" in r]
            L.append(f"| {preset} | {LABELS[t]} | {len(rs)} | {fmt(mean([r['ate_rmse'] for r in rs]), '.3f')} | "
                     f"{fmt(mean([r['rpe_mean'] for r in rs]), '.4f')} | "
                     f"{fmt(mean([r.get('features_per_frame') for r in rs]), '.0f')} | "
                     f"{fmt(mean([x['step_error_median_px'] for x in tr]), '.3f')} | "
                     f"{fmt(mean([x['error_after_10_median_px'] for x in tr]), '.2f')} "
                     f"({fmt(mean([x['error_after_10_p90_px'] for x in tr]), '.2f')}) | "
                     f"{fmt(mean([x.get('error_after_20_median_px') for x in tr]), '.2f')} "
                     f"({fmt(mean([x.get('error_after_20_p90_px') for x in tr]), '.2f')}) | "
                     f"{fmt(mean([x['step_gain'] for x in tr]), '.3f')} | "
                     f"{fmt(mean([r['track_ms'] for r in rs]), '.0f')} |")
    L.append("")
    L.append("## Run time\n")
    env = Path(args.runs) / "run_env.json"  # the setting the runs had (written by the last run), else this process's
    omp = json.loads(env.read_text()).get("OMP_NUM_THREADS") if env.exists() else os.environ.get("OMP_NUM_THREADS")
    L.append(f"Tracking time per frame (mean over all runs, this machine, OMP_NUM_THREADS={omp or 'all cores'}, "
             "measured inside `roft_vio`, other jobs sharing the machine; "
             "the estimator's time per published frame is in each run's metrics.json):\n")
    for t in args.trackers:
        L.append(f"- {LABELS[t]}: {fmt(mean(times[t]), '.0f')} ms/frame over {len(times[t])} runs")
    L.append("")
    if args.umavi:
        umavi_report(args, L)
    real = real_tracker_stats(args)
    if real is not None:
        L.append("## Real EuRoC: the trackers on V1_01 and MH_01 (`bench/tracker_eval --sections seq,temporal`)\n")
        L.append("The same two trackers on real images (the project's committed excerpts in `tests/data/euroc`: V1_01's first 40 "
                 "frames, MH_01's first 200; one thread, "
                 "other jobs sharing the machine): V1_01 end to end (the MAV on the ground), and MH_01's moving "
                 "camera, every consecutive pair with >= 1 cm baseline checked against the epipolar geometry of the "
                 "ground-truth relative pose (Sampson distance, undistorted px), as recorded and with the image gain "
                 "jumping every second; \"kept across a jump\": the share of the features before a jump still "
                 "tracked after it within 1 px. `docs/frontend.md` reads these numbers.\n")
        L.append(real.strip() + "\n")
    L.append("Tracking images coloured by track length (the paper's Fig. 10-11; blue new, red 20 frames or more): "
             "`roft_track SEQ --flow raft|klt` (RAFT: the default tracker; `--refine off --rejector kdtree`: the paper's) writes one per frame in `OUT/tracks/`.\n")
    if args.no_figures:
        L.append("")
        Path(args.report).write_text("\n".join(L) + "\n")
        print(f"experiment: wrote {args.report} (no figures)")
        return
    L.append("## Figures (seed 1)\n")
    for seq in args.sequences:
        for preset in args.presets:
            d = figures(args, args.seeds[0], seq, preset, runs_root)
            if d is not None:
                rel = os.path.relpath(d, Path(args.report).parent)
                L.append(f"- {seq[:5]} {preset}: [trajectories]({rel}/trajectory_xy.png), [RPE over time]({rel}/rpe_over_time.png), "
                         f"[RPE box plot]({rel}/rpe_box.png)")
    for preset in args.umavi:
        d = figures(args, args.umavi_seeds[0], None, preset, runs_root, umavi=True)
        if d is not None:
            rel = os.path.relpath(d, Path(args.report).parent)
            L.append(f"- UMA-VI profile {preset} (closed loop): [trajectories]({rel}/trajectory_xy.png), "
                     f"[RPE over time]({rel}/rpe_over_time.png), [RPE box plot]({rel}/rpe_box.png)")
    L.append("")
    Path(args.report).write_text("\n".join(L) + "\n")
    print(f"experiment: wrote {args.report}")


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--build", default=str(ROOT / "build"))
    ap.add_argument("--data", default=str(ROOT / "sim_data" / "exp"))
    ap.add_argument("--runs", default=None, help="default: sim_data/exp_runs_REANCHOR")
    ap.add_argument("--reanchor", default="depth", choices=["depth", "point"],
                    help="the estimator's re-anchoring rule (roft_vio --reanchor; default VINS-Mono's, depth)")
    ap.add_argument("--seeds", default="1,2,3")
    ap.add_argument("--duration", default="20", help="seconds of each trajectory rendered from its start, or full")
    ap.add_argument("--sequences", default="MH_05_difficult,V1_03_difficult,V2_03_difficult")
    ap.add_argument("--presets", default="normal,textureless,lighting,dark,aggressive")
    ap.add_argument("--trackers", default="raft,raft-paper,klt")
    ap.add_argument("--report", default=str(ROOT / "docs" / "results.md"))
    ap.add_argument("--figures", default=str(ROOT / "docs" / "results"))
    ap.add_argument("--report-only", action="store_true")
    ap.add_argument("--no-figures", action="store_true", help="write the report and runs.csv without the figures")
    ap.add_argument("--jobs", type=int, default=1, help="sequences run at the same time (each single-threaded)")
    ap.add_argument("--umavi", default="dark,lighting,textureless", help="UMA-VI presets ('' for none)")
    ap.add_argument("--umavi-duration", default="20")
    ap.add_argument("--umavi-seeds", default="1,2,3")
    args = ap.parse_args()
    if args.runs is None:
        args.runs = str(ROOT / "sim_data" / f"exp_runs_{args.reanchor}")
    args.seeds = [int(s) for s in args.seeds.split(",")]
    args.sequences = args.sequences.split(",")
    args.presets = args.presets.split(",")
    args.trackers = args.trackers.split(",")
    args.umavi = [p for p in args.umavi.split(",") if p]
    args.umavi_seeds = [int(s) for s in args.umavi_seeds.split(",")]
    for p in args.umavi:
        if p not in UMAVI_SCENARIOS:
            raise SystemExit(f"--umavi: unknown preset '{p}' (expected {', '.join(UMAVI_SCENARIOS)})")
    for t in args.trackers:
        if t not in TRACKERS:
            raise SystemExit(f"--trackers: unknown tracker '{t}' (expected {', '.join(TRACKERS)})")
    Path(args.runs).mkdir(parents=True, exist_ok=True)
    # --jobs sequences at a time, each run single-threaded (OMP_NUM_THREADS=1 is set for the children
    # when --jobs > 1: oversubscribed OpenMP threads spin and run several times slower).
    if args.jobs > 1:
        os.environ["OMP_NUM_THREADS"] = "1"
    if not args.report_only:
        (Path(args.runs) / "run_env.json").write_text(json.dumps(
            {"OMP_NUM_THREADS": os.environ.get("OMP_NUM_THREADS"), "jobs": args.jobs}) + "\n")

        def unit(seed, seq, preset):
            seq_dir = generate(args, seed, seq, preset)
            for t in args.trackers:
                t0 = time.time()
                run_tracker(args, seq_dir, Path(args.runs) / f"s{seed}" / f"{seq}_{preset}" / t, t)
                print(f"experiment: seed {seed} {seq} {preset} {t}: {time.time() - t0:.0f} s", flush=True)
        work = [(s, q, p) for s in args.seeds for q in args.sequences for p in args.presets]
        with concurrent.futures.ThreadPoolExecutor(max_workers=args.jobs) as pool:
            for f in [pool.submit(unit, *w) for w in work]:
                f.result()
            for f in [pool.submit(run_umavi, args, s, p) for s in args.umavi_seeds for p in args.umavi]:
                f.result()
    report(args)


if __name__ == "__main__":
    main()
