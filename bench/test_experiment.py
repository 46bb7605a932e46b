#!/usr/bin/python3
"""Tests of bench/experiment.py's report arithmetic (run by ctest as bench.experiment.report): the
head-to-head count the report's headline rests on, the goals section built from it, and the whole
report written from a fabricated runs folder (no binary is run)."""
import json
import os
import sys
import tempfile
import unittest
from pathlib import Path
from types import SimpleNamespace

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
import experiment  # noqa: E402


def run(ate, failed=False, resets=0, after20=(0.5, 2.0)):
    r = {"failed": failed}
    if not failed:
        r.update({"ate_rmse": ate, "rpe_mean": ate / 10, "sim3_scale": 1.0, "resets": resets, "track_ms": 10.0,
                  "track": {"step_error_median_px": 0.1, "step_gain": 1.0, "error_after_10_median_px": after20[0] / 2,
                            "error_after_10_p90_px": after20[1] / 2, "error_after_20_median_px": after20[0],
                            "error_after_20_p90_px": after20[1]}})
    return r


class HeadToHead(unittest.TestCase):
    def test_ties_win_failures_lose(self):
        rows = [
            (1, "MH_05_difficult", "normal", "raft", run(0.010)), (1, "MH_05_difficult", "normal", "klt", run(0.010)),
            (2, "MH_05_difficult", "normal", "raft", run(0.011)), (2, "MH_05_difficult", "normal", "klt", run(0.010)),
            (3, "MH_05_difficult", "normal", "raft", run(0.5)), (3, "MH_05_difficult", "normal", "klt", run(0, True)),
            (1, "V1_03_difficult", "dark", "raft", run(0, True)), (1, "V1_03_difficult", "dark", "klt", run(0.2)),
            (2, "V1_03_difficult", "dark", "raft", run(0, True)), (2, "V1_03_difficult", "dark", "klt", run(0, True)),
            (3, "V1_03_difficult", "dark", "raft", run(0.001)),  # no KLT run: not counted
            (1, "V2_03_difficult", "textureless", "raft", run(0.1)), (1, "V2_03_difficult", "textureless", "klt", run(0.2)),
        ]
        h = experiment.head_to_head(rows, "raft", "klt", ["normal", "dark"])
        wins = {(s, q[:5], p): w for s, q, p, w, _, _ in h}
        self.assertEqual(wins, {(1, "MH_05", "normal"): True,  # a tie wins
                                (2, "MH_05", "normal"): False,
                                (3, "MH_05", "normal"): True,  # KLT never initialized
                                (1, "V1_03", "dark"): False,  # RAFT never initialized
                                (2, "V1_03", "dark"): False})  # neither did: no win


class Report(unittest.TestCase):
    def test_goals_and_tables_from_a_runs_folder(self):
        with tempfile.TemporaryDirectory() as tmp:
            tmp = Path(tmp)
            ates = {  # (seed, sequence, preset): (raft, klt); None = never initialized
                (1, "MH_05_difficult", "lighting"): (0.002, 0.030), (2, "MH_05_difficult", "lighting"): (0.004, 0.003),
                (1, "V1_03_difficult", "lighting"): (0.007, 0.010), (2, "V1_03_difficult", "lighting"): (0.006, 0.011),
                (1, "MH_05_difficult", "textureless"): (0.1, None), (2, "MH_05_difficult", "textureless"): (0.2, 0.3),
                (1, "V1_03_difficult", "textureless"): (0.1, None), (2, "V1_03_difficult", "textureless"): (None, None),
            }
            for (seed, seq, preset), pair in ates.items():
                for t, ate in zip(("raft", "klt"), pair):
                    d = tmp / "runs" / f"s{seed}" / f"{seq}_{preset}" / t
                    d.mkdir(parents=True)
                    if ate is None:
                        (d / "failed.txt").write_text("never initialized\n")
                        continue
                    metrics = {k: v for k, v in run(ate).items() if k != "track"}
                    metrics["track"] = "all"  # roft_vio's --track mode, as its metrics.json names it
                    (d / "metrics.json").write_text(json.dumps(metrics))
                    if (seed, seq, preset) == (2, "MH_05_difficult", "textureless"):
                        continue  # a run not scored (bench/track_vs_truth.py failed or not yet run)
                    (d / "track.json").write_text(json.dumps([run(ate, after20=(0.3, 1.0) if t == "raft" else (0.7, 2.5))["track"]]))
            args = SimpleNamespace(runs=str(tmp / "runs"), data=str(tmp / "data"), report=str(tmp / "results.md"),
                                   figures=str(tmp / "results"), seeds=[1, 2],
                                   sequences=["MH_05_difficult", "V1_03_difficult"],
                                   presets=["lighting", "textureless"], trackers=["raft", "klt"], reanchor="depth",
                                   duration="20", umavi=[], no_figures=True, report_only=True,
                                   build=str(tmp / "no_build"))
            experiment.report(args)
            text = Path(args.report).read_text()
            self.assertIn("ATE <= KLT's on **3 of 4** non-textureless runs (lighting 3 of 4); held out: **1 of 2**", text)
            self.assertIn("Runs where RAFT (roft) is behind KLT (ATE RMSE, m): MH_05 lighting s2 0.0040 against 0.0030", text)
            self.assertIn("better than KLT's on **2 of 2** (MH_05 0.0030 against 0.0165; V1_03 0.0065 against 0.0105)", text)
            self.assertIn("textureless, RAFT (roft): initialized on 3 of 4", text)
            self.assertIn("textureless, KLT: initialized on 1 of 4", text)
            self.assertIn("lighting under (0.30 (1.00) against 0.70 (2.50) px after 20 frames)", text)
            self.assertNotIn("**RAFT (paper)** =", text)  # only the trackers run are described
            csv = (tmp / "results" / "runs.csv").read_text().splitlines()
            self.assertEqual(len(csv), 1 + 16)
            self.assertEqual(csv[0].split(",")[:6], ["seed", "sequence", "preset", "tracker", "failed", "ate_rmse_m"])


if __name__ == "__main__":
    unittest.main()
