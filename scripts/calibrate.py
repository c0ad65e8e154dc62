#!/usr/bin/env python3
"""Calibrates the synthetic profiles (configs/synthetic_profiles.json) to the paper.

The fit, documented in docs/calibration.md:

1. Selection rates, closed form, from the paper's "w/o Both (Baseline)" row of Table 3 only.
   Without corrections a step succeeds when the first candidate moves the grasp the right way
   by >= 10 % of the travel range, and its selection is valid when all three candidates do.
   With first-choice error shares taken from the paper's explanations (ratios below) and a
   scale k:
       Task Succ. = 1 - k (r_opp + r_small + r_oos / 3) - p_unparsable
       Sel. Succ. = (1 - k (r_opp + r_small + r_oos) - p_unparsable) (1 - p_fallback_invalid)
   (a hallucinated id lands in one of three places; only in the first does the step fail).
2. One checker parameter per profile where the paper explains a row by a checker, fitted by
   bisection through the real loop (replanbench ablate on the kinematic stand-in, so the fit
   isolates the models from the simulator's own execution failures):
     o4-mini:       the External Correction Model's false-negative logit (fn_logit_base), to
                    the "Full" row's Task Succ. (72 %): the paper attributes the drop from 100 %
                    to visual false negatives.
     5.4-mini-none: the Internal Correction Model's detection rate, to the "w/o External" row's
                    Task Succ. (89 %): the paper says internal correction filters opposite
                    proposals only partly for this model.
   5.4-mini-medium has no checker row to explain (every corrected row is 100 %): its checker
   parameters stay at their documented defaults.
Every other cell of Table 3 is a prediction, reported beside the paper by scripts/reproduce.

Usage: scripts/calibrate.py [--binary build/replanbench] [--seeds 0 1 2] [--dry-run]
"""
import argparse
import json
import os
import shutil
import sqlite3
import subprocess
import sys
import tempfile

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
PROFILES = os.path.join(ROOT, "configs", "synthetic_profiles.json")

# Table 3 of the paper (Task Succ., Sel. Succ.) in percent.
PAPER = {
    "o4-mini": {"none": (94, 86), "external": (61, None), "internal": (100, 100), "full": (72, 100)},
    "5.4-mini-medium": {"none": (99, 97), "external": (100, None), "internal": (100, 100),
                        "full": (100, 100)},
    "5.4-mini-none": {"none": (87, 85), "external": (83, None), "internal": (89, 87),
                      "full": (94, 87)},
}

# Shares of the first-choice errors (opposite direction, too small, hallucinated id), from the
# paper's explanations: the reasoning configurations "occasionally generated invalid or
# hallucinated candidates" (no preferred kind: equal shares); 5.4-mini none was "frequently
# proposing opposite directions" (mostly sign errors, some too-small moves, no hallucinations).
RATIOS = {
    "o4-mini": (1 / 3, 1 / 3, 1 / 3),
    "5.4-mini-medium": (1 / 3, 1 / 3, 1 / 3),
    "5.4-mini-none": (0.8, 0.2, 0.0),
}

# The checker parameter fitted per profile: (JSON path, correction row, low, high, increasing?)
CHECKER_FITS = {
    "o4-mini": (("external", "fn_logit_base"), "full", -8.0, 2.0, False),
    "5.4-mini-none": (("internal", "detection"), "internal", 0.0, 1.0, True),
}


def fit_selection(profile, name):
    ts, ss = (v / 100 for v in PAPER[name]["none"])
    r_opp, r_small, r_oos = RATIOS[name]
    fmt = profile["format"]
    unparsable = fmt["p_truncated"] + fmt["p_wrong_keys"]
    k = (1 - ts - unparsable) / (r_opp + r_small + r_oos / 3)
    first_valid = 1 - k * (r_opp + r_small + r_oos) - unparsable
    fallback = 1 - ss / first_valid
    sel = profile["selection"]
    sel["p_opposite"] = round(k * r_opp, 5)
    sel["p_too_small"] = round(k * r_small, 5)
    sel["p_out_of_set"] = round(k * r_oos, 5)
    sel["p_fallback_invalid"] = round(max(0.0, fallback), 5)
    return sel


def task_success(db):
    con = sqlite3.connect(db)
    n, ok = con.execute(
        "SELECT COUNT(*), SUM(outcome = 'Success' AND judge_task_success = 1) FROM steps "
        "WHERE outcome != 'InfraError'").fetchone()
    con.close()
    return (ok or 0) / max(1, n)


def simulate(binary, profiles, name, corrections, seeds, work):
    """Task Succ. of table3 under `corrections` with `profiles`, on the kinematic stand-in."""
    root = os.path.join(work, "root")
    if not os.path.exists(root):
        os.makedirs(os.path.join(root, "configs"))
        for d in ("models", "prompts", "scenarios"):
            os.symlink(os.path.join(ROOT, d), os.path.join(root, d))
    with open(os.path.join(root, "configs", "synthetic_profiles.json"), "w") as f:
        json.dump(profiles, f, indent=2)
    grid = {"name": "calibration", "vlms": ["synthetic:" + name], "env": "kinematic",
            "seeds": seeds,
            "experiments": [{"scenarios": "scenarios/table3", "corrections": [corrections]}]}
    grid_file = os.path.join(work, "grid.json")
    with open(grid_file, "w") as f:
        json.dump(grid, f)
    out = os.path.join(work, "run")
    shutil.rmtree(out, ignore_errors=True)
    env = dict(os.environ, REPLANBENCH_ROOT=root)
    subprocess.run([binary, "ablate", "--grid", grid_file, "--out", out, "--jobs", "2",
                    "--quiet"], check=True, env=env, stdout=subprocess.DEVNULL)
    return task_success(os.path.join(out, "run.sqlite"))


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("--binary", default=os.path.join(ROOT, "build", "replanbench"))
    ap.add_argument("--seeds", type=int, nargs="+", default=[0],
                    help="run seeds of the fit (grids/paper.json uses [0])")
    ap.add_argument("--iterations", type=int, default=8)
    ap.add_argument("--dry-run", action="store_true", help="print, do not write the profiles")
    args = ap.parse_args()

    with open(PROFILES) as f:
        profiles = json.load(f)
    log = []
    for name in PAPER:
        sel = fit_selection(profiles[name], name)
        log.append(f"{name}: selection {json.dumps(sel)} (closed form, w/o Both row)")
        print(log[-1], flush=True)

    with tempfile.TemporaryDirectory() as work:
        for name, (path, row, lo, hi, increasing) in CHECKER_FITS.items():
            target = PAPER[name][row][0] / 100
            block, key = path
            original = profiles[name][block][key]

            def at(value):
                profiles[name][block][key] = round(value, 4)
                ts = simulate(args.binary, profiles, name, row, args.seeds, work)
                print(f"  {name} {block}.{key} = {value:.4f}: Task Succ. ({row}) {100 * ts:.1f} % "
                      f"(target {100 * target:.0f} %)", flush=True)
                return ts

            # the target must lie between the ends, in the expected direction; otherwise the
            # parameter cannot explain the row in this harness, and it is left as it was
            ts_lo, ts_hi = at(lo), at(hi)
            if not ((ts_lo <= target <= ts_hi) if increasing else (ts_hi <= target <= ts_lo)):
                profiles[name][block][key] = original
                log.append(f"{name}: {block}.{key} NOT fitted: over [{lo}, {hi}] Task Succ. "
                           f"({row}) runs from {100 * ts_lo:.1f} % to {100 * ts_hi:.1f} %, which "
                           f"does not bracket the paper's {100 * target:.0f} %; left at {original}")
                print(log[-1], flush=True)
                continue
            for _ in range(args.iterations):
                mid = (lo + hi) / 2
                ts = at(mid)
                # TS rises with detection, falls with the false-negative logit
                if (ts < target) == increasing:
                    lo = mid
                else:
                    hi = mid
            profiles[name][block][key] = round((lo + hi) / 2, 4)
            log.append(f"{name}: {block}.{key} = {profiles[name][block][key]} "
                       f"(bisection to the {row} row's Task Succ. {100 * target:.0f} %)")
            print(log[-1], flush=True)

    if args.dry_run:
        return 0
    profiles.setdefault("$comment", "")
    with open(PROFILES, "w") as f:
        json.dump(profiles, f, indent=2)
        f.write("\n")
    print(f"calibrate: wrote {PROFILES}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
