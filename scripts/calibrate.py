#!/usr/bin/env python3
"""Calibrates the synthetic profiles (configs/synthetic_profiles.json) to the paper's Table 3.

What is fitted to which cell, and what is set by hand and why, is declared in
configs/calibration.json (the report reads the same file for paper_comparison's Basis column).
Per profile the declared targets are the "w/o Both" row (corrections none) and at most one other
row; every other cell of the paper is a prediction.

The fit runs the real loop: for each declared parameter, in the declared order, a 1-D root
finder (a bracket from the committed value by the declared step, doubled until it brackets,
then Illinois regula falsi) evaluates the parameter with `replanbench ablate` on a generated grid
(the declared scenarios, environment, seeds and loop options; only the profile and correction
configuration of the target) and reads Task / Selection Success from the run's SQLite database
with the report's definitions (episode ends at the first failed step, unreached steps fail, Sel.
Succ. over reached steps, infrastructure errors left out). The evaluation set is fixed and
seeded, so the fit is reproducible: the same inputs give the same evaluations. The value kept is
the evaluated one closest to the target. The final evaluation of each declared row is reported
again through `replanbench report` (its clustered Wilson intervals over seeds x trials).

The fit's seeds (declared "seeds", 100-104) are not the seeds the committed tables report
(declared "reported_seeds", 0-4): after each row is fitted, the same row is run again at the
reported seeds, and docs/calibration.md shows both residuals (in-sample and on the reported
seeds). A parameter that ends at an end of its declared range is "at bound": not fitted (the
fit could not move it further), reported as such in the doc and marked "at_bound" in
configs/calibration.json, so that the report's Basis says so too.

Outputs: configs/synthetic_profiles.json (fitted values), results/calibration/fit.json (every
evaluation, the residuals, the wall time), the "at_bound" marks in configs/calibration.json and
docs/calibration.md (rendered from the declarations, the profiles and fit.json only).

Usage:
  scripts/calibrate.py                       # fit (MuJoCo, seeds 100-104), write all four files
  scripts/calibrate.py --env kinematic --seeds 0 1 --dry-run
  scripts/calibrate.py --extra-args "--jobs 2"   # passed through to replanbench ablate
  scripts/calibrate.py --render              # re-render docs/calibration.md from fit.json
  scripts/calibrate.py --check               # exit 1 unless the doc, the profiles and the
                                             # at_bound marks match fit.json
"""
import argparse
import copy
import hashlib
import json
import os
import shlex
import shutil
import sqlite3
import subprocess
import sys
import tempfile
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
PROFILES = os.path.join(ROOT, "configs", "synthetic_profiles.json")
DECLARATIONS = os.path.join(ROOT, "configs", "calibration.json")
PAPER_VALUES = os.path.join(ROOT, "configs", "paper_values.json")
FIT_RESULTS = os.path.join(ROOT, "results", "calibration", "fit.json")
DOC = os.path.join(ROOT, "docs", "calibration.md")

ROW_LABEL = {"none": "w/o Both (Baseline)", "external": "w/o Internal",
             "internal": "w/o External", "full": "Full (Internal + External)"}
METRIC_LABEL = {"task": "Task Succ.", "selection": "Sel. Succ.", "latency": "selection time"}
CORRECTIONS = ("none", "external", "internal", "full")


class DeclarationError(Exception):
    pass


# ----------------------------------------------------------------------------- declarations

def load_json(path):
    with open(path) as f:
        return json.load(f)


def check_declarations(decl, profiles):
    """Raises DeclarationError unless the declarations obey the rules the report relies on."""
    for key in decl:
        if key not in ("description", "fit", "profiles", "findings", "$comment"):
            raise DeclarationError(f"{DECLARATIONS}: unknown key '{key}'")
    for name, p in decl["profiles"].items():
        if name not in profiles:
            raise DeclarationError(f"{DECLARATIONS}: profiles.{name}: no such synthetic profile")
        rows = set()
        for i, fit in enumerate(p["fits"]):
            where = f"{DECLARATIONS}: profiles.{name}.fits[{i}]"
            if fit["corrections"] not in CORRECTIONS or fit["metric"] not in ("task", "selection"):
                raise DeclarationError(f"{where}: corrections / metric")
            lo, hi = fit["range"]
            if not lo < hi or fit["step"] <= 0 or fit["slope"] == 0:
                raise DeclarationError(f"{where}: range must be [lo, hi] with lo < hi, step > 0, slope != 0")
            if fit["corrections"] != "none":
                rows.add(fit["corrections"])
            if "splits_into" in fit and abs(sum(fit["splits_into"].values()) - 1) > 1e-6:
                raise DeclarationError(f"{where}: splits_into shares must sum to 1")
            get_param(profiles[name], fit)  # the parameter exists
        if len(rows) > 1:
            raise DeclarationError(f"{DECLARATIONS}: profiles.{name}: more than one declared row "
                                   f"besides w/o Both ({', '.join(sorted(rows))})")
        fitted = {(f["corrections"], f["metric"]) for f in p["fits"]}
        for j, h in enumerate(p["set_by_hand"]):
            for c in h["cells"]:
                if (c["corrections"], c["metric"]) in fitted:
                    raise DeclarationError(f"{DECLARATIONS}: profiles.{name}.set_by_hand[{j}]: "
                                           f"cell {c} is also fitted")


def path_get(profile, dotted):
    node = profile
    for part in dotted.split("."):
        node = node[part]
    return node


def path_set(profile, dotted, value):
    parts = dotted.split(".")
    node = profile
    for part in parts[:-1]:
        node = node[part]
    if parts[-1] not in node:
        raise DeclarationError(f"profile has no parameter {dotted}")
    node[parts[-1]] = value


def get_param(profile, fit):
    if "splits_into" in fit:
        return sum(path_get(profile, k) for k in fit["splits_into"])
    return path_get(profile, fit["parameter"])


def set_param(profile, fit, value):
    if "splits_into" in fit:
        for k, share in fit["splits_into"].items():
            path_set(profile, k, round(value * share, 6))
    else:
        path_set(profile, fit["parameter"], round(value, 6))


# ----------------------------------------------------------------------------- metrics

def cell_metrics(db):
    """(task_successes, task_n, sel_successes, sel_n) of the run's one cell, as the report
    counts them (metrics.h): complete episodes only; steps 1..num_steps, a missing or
    NotReached row fails Task Succ.; Sel. Succ. over reached steps; InfraError steps (and the
    steps after one) left out."""
    con = sqlite3.connect(db)
    episodes = con.execute(
        "SELECT episode_key, num_steps FROM episodes WHERE status = 'complete'").fetchall()
    rows = {}
    for key, idx, outcome, task, sel in con.execute(
            "SELECT episode_key, step_index, outcome, judge_task_success, judge_selection_valid "
            "FROM steps"):
        rows[(key, idx)] = (outcome, task, sel)
    con.close()
    ts = tn = ss = sn = 0
    for key, num_steps in episodes:
        for i in range(1, num_steps + 1):
            outcome, task, sel = rows.get((key, i), ("NotReached", 0, 0))
            if outcome == "InfraError":
                break
            tn += 1
            ts += int(outcome == "Success" and bool(task))
            if outcome != "NotReached":
                sn += 1
                ss += int(bool(sel) and outcome not in ("SelectionFailure", "Unexecutable"))
    return ts, tn, ss, sn


def strip_comments(node):
    if isinstance(node, dict):
        return {k: strip_comments(v) for k, v in node.items() if not k.startswith("$")}
    return node


def file_sha256(path):
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for chunk in iter(lambda: f.read(1 << 20), b""):
            h.update(chunk)
    return h.hexdigest()


class Evaluator:
    """Runs `replanbench ablate` for one (profile, corrections) cell. Results are kept under
    WORK/runs/<key>/ (key: the profile without comments, the cell and the fit settings), so a
    fit that is stopped and started again reuses what it already ran; after a change to the
    loop, the simulator or the scenarios, run with --fresh."""

    def __init__(self, args, decl, work):
        self.args, self.decl, self.work = args, decl, work
        self.runs = 0
        self.reused = 0
        self.used = {}  # key -> wall time of the run (this invocation's or an earlier one's)
        self.root = os.path.join(work, "root")
        shutil.rmtree(self.root, ignore_errors=True)
        os.makedirs(os.path.join(self.root, "configs"))
        for d in os.listdir(ROOT):
            if d not in ("configs", ".git") and not d.startswith("build"):
                os.symlink(os.path.join(ROOT, d), os.path.join(self.root, d))
        for f in os.listdir(os.path.join(ROOT, "configs")):
            if f != "synthetic_profiles.json":
                os.symlink(os.path.join(ROOT, "configs", f), os.path.join(self.root, "configs", f))

    def grid(self, name, corrections, seeds=None):
        fit = self.decl["fit"]
        return {"name": "calibration", "description": "scripts/calibrate.py evaluation (SYNTHETIC)",
                "vlms": ["synthetic:" + name], "env": self.args.env,
                "seeds": seeds or self.args.seeds,
                "experiments": [{"scenarios": fit["scenarios"], "corrections": [corrections]}],
                "loop": fit["loop"]}

    def key(self, profiles, name, corrections, seeds=None):
        blob = json.dumps({"profile": strip_comments(profiles[name]),
                           "grid": self.grid(name, corrections, seeds),
                           "extra_args": self.args.extra_args}, sort_keys=True)
        return hashlib.sha256(blob.encode()).hexdigest()[:16]

    def done(self, profiles, name, corrections):
        key = self.key(profiles, name, corrections)
        return os.path.exists(os.path.join(self.work, "runs", key, "calibrate-result.json"))

    def __call__(self, profiles, name, corrections, seeds=None):
        key = self.key(profiles, name, corrections, seeds)
        out = os.path.join(self.work, "runs", key)
        done = os.path.join(out, "calibrate-result.json")
        if os.path.exists(done):
            result = load_json(done)
            if key not in self.used:
                self.reused += 1
            self.used[key] = result["wall_s"]
            return result
        with open(os.path.join(self.root, "configs", "synthetic_profiles.json"), "w") as f:
            json.dump(profiles, f, indent=2)
        grid_file = os.path.join(self.work, f"grid-{key}.json")
        with open(grid_file, "w") as f:
            json.dump(self.grid(name, corrections, seeds), f)
        shutil.rmtree(out, ignore_errors=True)
        cmd = [self.args.binary, "ablate", "--grid", grid_file, "--out", out, "--quiet"]
        cmd += shlex.split(self.args.extra_args)
        env = dict(os.environ, REPLANBENCH_ROOT=self.root)
        t0 = time.monotonic()
        subprocess.run(cmd, check=True, env=env, stdout=subprocess.DEVNULL)
        self.runs += 1
        ts, tn, ss, sn = cell_metrics(os.path.join(out, "run.sqlite"))
        result = {"task": [ts, tn], "selection": [ss, sn], "run": out,
                  "wall_s": round(time.monotonic() - t0, 1)}
        with open(done, "w") as f:
            json.dump(result, f)
        self.used[key] = result["wall_s"]
        return result


def rate(pair):
    return pair[0] / max(1, pair[1])


# ----------------------------------------------------------------------------- the fit

def solve_row(evaluate, fits, x0s, targets, tol, max_evals, out_of_time=lambda: False):
    """Fits the parameters of one row together, each by its own 1-D secant iteration: every
    evaluation runs the row once and gives each parameter its metric (Task Succ. does not
    depend on the fallback rate, so the row's two parameters are fitted from the same runs).
    The first step of a parameter is a Newton step with its declared prior slope; later steps
    are secants through its last two distinct points, falling back to the prior slope where the
    secant is flat or has the wrong sign (a plateau of the step function of a fixed evaluation
    set). Steps are clamped to the declared range and to at most 4 declared steps. Returns
    (xs_best, evaluations, status); the kept point is the evaluated one with the smallest
    largest residual."""
    xs = list(x0s)
    evals = []  # (xs, ys)
    while True:
        ys = evaluate(xs)
        evals.append((list(xs), list(ys)))
        if all(abs(y - t) <= tol + 1e-9 for y, t in zip(ys, targets)):
            status = "within tolerance"
            break
        if len(evals) >= max_evals:
            status = "evaluation limit reached (the closest evaluation is kept)"
            break
        if out_of_time():
            status = "time budget reached (the closest evaluation is kept)"
            break
        new = []
        for i, fit in enumerate(fits):
            x, y, t = xs[i], ys[i], targets[i]
            if abs(y - t) <= tol + 1e-9:
                new.append(x)
                continue
            slope = fit["slope"]
            prev = [(e[0][i], e[1][i]) for e in evals[:-1] if abs(e[0][i] - x) > 1e-12]
            if prev:
                px, py = prev[-1]
                secant = (y - py) / (x - px)
                if secant * fit["slope"] > 0 and abs(secant) >= abs(fit["slope"]) / 10:
                    slope = secant
            lo, hi = fit["range"]
            dx = (t - y) / slope
            dx = max(-4 * fit["step"], min(4 * fit["step"], dx))
            new.append(min(hi, max(lo, x + dx)))
        if all(abs(a - b) < 1e-12 for a, b in zip(new, xs)):
            status = "at the end of the declared range (the closest evaluation is kept)"
            break
        xs = new
    best = min(evals, key=lambda e: max(abs(y - t) for y, t in zip(e[1], targets)))
    return best[0], evals, status


def at_bound(fit, value):
    """"lower" or "upper" when a fitted value ends at an end of its declared range, else None."""
    lo, hi = fit["range"]
    if abs(value - lo) <= 1e-9:
        return "lower"
    if abs(value - hi) <= 1e-9:
        return "upper"
    return None


def mark_bounds(decl, results):
    """Writes each fit's "at_bound" into the declarations (removed where it is not at a bound)."""
    for name, p in decl["profiles"].items():
        r = results["profiles"].get(name, {})
        for fit in p["fits"]:
            fr = next((x for x in r.get("fits", []) if x["parameter"] == fit["parameter"]
                       and x["corrections"] == fit["corrections"]), None)
            bound = fr.get("at_bound") if fr else None
            if bound:
                fit["at_bound"] = bound
            else:
                fit.pop("at_bound", None)


def write_declarations(decl):
    with open(DECLARATIONS, "w") as f:
        json.dump(decl, f, indent=2)
        f.write("\n")


def paper_value(paper, column, corrections, metric):
    for v in paper["values"]:
        if (v["table"] == "Table 3" and v.get("vlm_column") == column
                and v["corrections"] == corrections and v["metric"] == metric):
            return v["value"]
    raise DeclarationError(f"{PAPER_VALUES}: no Table 3 value {column} / {corrections} / {metric}")


def report_intervals(binary, run_dir, root, work):
    """The report's Task / Sel. Succ. cells ("91% [83, 95]") of a run's one cell."""
    out = os.path.join(work, "report-" + os.path.basename(run_dir))
    subprocess.run([binary, "report", "--db", run_dir, "--out", out, "--quiet",
                    "--max-timeline-episodes", "0"], check=True,
                   env=dict(os.environ, REPLANBENCH_ROOT=root), stdout=subprocess.DEVNULL)
    rows = load_json(os.path.join(out, "metrics.json"))["rows"]
    row = next(r for r in rows if r["Set"] == "table3")
    return {"task": row["Task Succ. [95% CI]"], "selection": row["Sel. Succ. [95% CI]"],
            "deff": row["deff"]}


def refresh_intervals(args, decl, results):
    """Re-reads the report's intervals of every row from its kept runs (after a change to the
    report's statistics), without running anything else."""
    ev = Evaluator(args, decl, args.work)
    for r in results["profiles"].values():
        for row in r["rows"].values():
            for part in (row, row.get("reported")):
                if part and "run" in part:
                    part.update({"report_" + k: v for k, v in report_intervals(
                        args.binary, os.path.join(args.work, part["run"]), ev.root,
                        args.work).items()})
    return results


def run_fit(args, decl, profiles, paper):
    fit_cfg = decl["fit"]
    t_start = time.monotonic()
    deadline = t_start + 60 * args.budget_minutes if args.budget_minutes else None
    results = {"env": args.env, "seeds": args.seeds, "reported_seeds": args.reported_seeds,
               "scenarios": fit_cfg["scenarios"],
               "extra_args": args.extra_args, "tolerance": fit_cfg["tolerance"],
               "max_evaluations": fit_cfg["max_evaluations"], "git_revision": git_revision(),
               "profiles": {}}
    if args.fresh:
        shutil.rmtree(os.path.join(args.work, "runs"), ignore_errors=True)
    os.makedirs(args.work, exist_ok=True)
    ev = Evaluator(args, decl, args.work)
    for name, p in decl["profiles"].items():
        if args.profiles and name not in args.profiles:
            if name in args.previous.get("profiles", {}):
                results["profiles"][name] = args.previous["profiles"][name]
            continue
        column = p["paper_column"]
        out = {"fits": [], "rows": {}}
        rows = []
        for fit in p["fits"]:
            if fit["corrections"] not in rows:
                rows.append(fit["corrections"])
        for corrections in rows:
            fits = [f for f in p["fits"] if f["corrections"] == corrections]
            targets = [paper_value(paper, column, f["corrections"], f["metric"]) for f in fits]
            x0s = [get_param(profiles[name], f) for f in fits]
            def evaluate(xs, fits=fits, targets=targets, corrections=corrections):
                trial = copy.deepcopy(profiles)
                for f, x in zip(fits, xs):
                    set_param(trial[name], f, x)
                r = ev(trial, name, corrections)
                ys = [rate(r[f["metric"]]) for f in fits]
                desc = ", ".join(f"{f['parameter']} = {x:.5g}: {METRIC_LABEL[f['metric']]} "
                                 f"{100 * y:.1f} % (target {100 * t:.0f} %)"
                                 for f, x, y, t in zip(fits, xs, ys, targets))
                print(f"  {name} {corrections}: {desc} [{r['wall_s']} s]", flush=True)
                return ys

            def out_of_time():
                return deadline is not None and time.monotonic() > deadline

            if out_of_time() and not ev.done(profiles, name, corrections):
                out["fits"] += [{"parameter": f["parameter"], "corrections": corrections,
                                 "metric": f["metric"], "paper": t,
                                 "start": round(x0s[i], 6), "value": round(x0s[i], 6),
                                 "status": "not run: the time budget ran out", "evaluations": [],
                                 "achieved": None} for i, (f, t) in enumerate(zip(fits, targets))]
                print(f"{name} {corrections}: not run (time budget)", flush=True)
                continue
            xs, evals, status = solve_row(evaluate, fits, x0s, targets, fit_cfg["tolerance"],
                                          fit_cfg["max_evaluations"], out_of_time)
            for f, x in zip(fits, xs):
                set_param(profiles[name], f, x)
            final = ev(profiles, name, corrections)  # reused
            # the same row at the seeds the committed tables report: out of sample
            reported = ev(profiles, name, corrections, args.reported_seeds)
            for i, (f, t) in enumerate(zip(fits, targets)):
                value = round(get_param(profiles[name], f), 6)
                bound = at_bound(f, value)
                out["fits"].append({
                    "parameter": f["parameter"], "corrections": corrections,
                    "metric": f["metric"], "paper": t, "start": round(x0s[i], 6),
                    "value": value, "status": status, "at_bound": bound,
                    "evaluations": [[round(e[0][i], 6), round(e[1][i], 4)] for e in evals],
                    "achieved": final[f["metric"]], "reported": reported[f["metric"]]})
                print(f"{name}: {f['parameter']} = {value:.6g} ({status}"
                      + (f"; at its {bound} bound" if bound else "") + ")", flush=True)
            row = {"task": final["task"], "selection": final["selection"]}
            row.update({"report_" + k: v for k, v in
                        report_intervals(args.binary, final["run"], ev.root, args.work).items()})
            row["run"] = os.path.relpath(final["run"], args.work)
            row["reported"] = {"task": reported["task"], "selection": reported["selection"],
                               "run": os.path.relpath(reported["run"], args.work)}
            row["reported"].update({"report_" + k: v for k, v in report_intervals(
                args.binary, reported["run"], ev.root, args.work).items()})
            out["rows"][corrections] = row
        results["profiles"][name] = out
    results["evaluations_run"] = ev.runs
    results["evaluations_reused"] = ev.reused
    results["evaluation_wall_s"] = round(sum(ev.used.values()), 1)
    results["wall_s"] = round(time.monotonic() - t_start, 1)
    return results


def git_revision():
    try:
        return subprocess.run(["git", "-C", ROOT, "rev-parse", "--short", "HEAD"], check=True,
                              capture_output=True, text=True).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        return "unknown"


# ----------------------------------------------------------------------------- the document

def pct(x):
    return f"{100 * x:.1f} %"


def fmt_value(v):
    return f"{v:.6g}"


def render_doc(decl, profiles, paper, results):
    fc = decl["fit"]
    L = []
    L.append("# Calibration of the synthetic profiles")
    L.append("")
    L.append("<!-- Written by scripts/calibrate.py from configs/calibration.json, "
             "configs/synthetic_profiles.json and results/calibration/fit.json; do not edit. "
             "`scripts/calibrate.py --check` (ctest calibration_doc) fails when it is stale. -->")
    L.append("")
    L.append("The built-in models `synthetic:o4-mini`, `synthetic:5.4-mini-medium` and "
             "`synthetic:5.4-mini-none` are seeded stand-ins whose behaviour lives in "
             "`configs/synthetic_profiles.json`; every number they produce is SYNTHETIC. "
             "`configs/calibration.json` declares which parameter is fitted to which of the "
             "paper's Table 3 cells and which parameters are set by hand, and why; "
             "`scripts/calibrate.py` fits the declared ones by running the real loop; the "
             "report's `paper_comparison` reads the same declarations for its Basis column.")
    L.append("")
    L.append("## How the fit runs")
    L.append("")
    reported = results.get("reported_seeds")
    seeds_note = (f"held out: the committed tables report seeds {reported}"
                  if reported and not set(results["seeds"]) & set(reported)
                  else "the seeds the committed tables report: not held out")
    L.append(f"- Environment `{results['env']}`, fit seeds {results['seeds']} ({seeds_note}), "
             f"scenarios "
             f"`{results['scenarios']}` (20 trials x 5 steps per seed), loop options as "
             f"`grids/paper.json`; extra `replanbench ablate` arguments: "
             f"`{results['extra_args'] or '(none)'}`; tree at `{results['git_revision']}`.")
    L.append("- Per declared row, in order (w/o Both first): each evaluation is one `replanbench "
             "ablate` run of only that profile and correction configuration on the fixed, "
             "seeded evaluation set, and gives every parameter fitted to the row its metric "
             "(Task Succ. does not depend on the fallback rate, so the w/o Both row's two "
             "parameters are fitted from the same runs). Each parameter moves by its own 1-D "
             "secant iteration from the committed value: a Newton step with the declared prior "
             "slope first, then secants through its last two points (the prior slope where the "
             "secant is flat or has the wrong sign), clamped to the declared range and to four "
             f"declared steps. A row stops within {pct(results['tolerance'])} of every target "
             f"or after {results['max_evaluations']} evaluations, keeping the evaluated point "
             "with the smallest largest residual. The same inputs give the same evaluations "
             "(runs are cached by content under `build/calibration/`, so a restarted fit "
             "reuses them).")
    L.append("- Task / Selection Success are counted as the report counts them (the episode ends "
             "at its first failed step and its unreached steps fail; Sel. Succ. over reached "
             "steps); the intervals below are the report's (clustered Wilson 95 %, clusters = "
             "scenarios: a scenario's steps under every seed form one cluster).")
    L.append(f"- Cost: {results['evaluations_run'] + results.get('evaluations_reused', 0)} "
             f"ablate runs ({results.get('evaluations_reused', 0)} of them from an earlier, "
             f"interrupted invocation), {results.get('evaluation_wall_s', 0) / 60:.0f} min of "
             f"ablate wall time in all (this invocation: {results['wall_s'] / 60:.0f} min) on a "
             "2-core machine shared with other work; the load, not the fit, sets these times.")
    L.append("")
    L.append("## Declared targets and fitted values")
    L.append("")
    L.append("| profile | parameter | target cell | paper | start | fitted | achieved | "
             "evaluations | status |")
    L.append("|---|---|---|---|---|---|---|---|---|")
    for name, p in decl["profiles"].items():
        r = results["profiles"].get(name)
        for fit in p["fits"]:
            fr = next((x for x in (r or {}).get("fits", []) if x["parameter"] == fit["parameter"]
                       and x["corrections"] == fit["corrections"]), None)
            cell = f"{ROW_LABEL[fit['corrections']]}, {METRIC_LABEL[fit['metric']]}"
            target = paper_value(paper, p["paper_column"], fit["corrections"], fit["metric"])
            if fr is None:
                L.append(f"| {name} | `{fit['parameter']}` | {cell} | {pct(target)} | | "
                         "not run | | | |")
                continue
            a = fr["achieved"]
            if a is None:
                L.append(f"| {name} | `{fit['parameter']}` | {cell} | {pct(target)} | "
                         f"{fmt_value(fr['start'])} | not run | | | {fr['status']} |")
                continue
            evals = "; ".join(f"{fmt_value(x)} → {pct(y)}" for x, y in fr["evaluations"])
            fitted = fmt_value(fr["value"])
            status = fr["status"]
            if fr.get("at_bound"):
                fitted += " (at bound: not fitted)"
                status = (f"at its {fr['at_bound']} bound {fmt_value(fr['value'])}: the cell "
                          f"does not determine it, so it is not fitted ({status})")
            L.append(f"| {name} | `{fit['parameter']}` | {cell} | {pct(target)} | "
                     f"{fmt_value(fr['start'])} | {fitted} | "
                     f"{pct(rate(a))} ({a[0]}/{a[1]}) | {evals} | {status} |")
    L.append("")
    L.append("Why each parameter explains its cell:")
    L.append("")
    for name, p in decl["profiles"].items():
        for fit in p["fits"]:
            extra = ""
            if "splits_into" in fit:
                shares = ", ".join(f"`{k.split('.')[-1]}` {v:.3g}"
                                   for k, v in fit["splits_into"].items())
                extra = f" (the sum of the first-choice error rates, split {shares})"
            L.append(f"- {name}, `{fit['parameter']}`{extra}: {fit['why']}.")
    L.append("")
    L.append("## Residuals: in-sample and on the reported seeds")
    L.append("")
    held_out = (results.get("reported_seeds") is not None
                and not set(results["seeds"]) & set(results["reported_seeds"]))
    if not held_out:
        L.append(f"**Not held out.** This fit ran on seeds {results['seeds']}, the seeds the "
                 "committed tables report, so its residuals are in-sample only and its "
                 "fitted cells say nothing out of sample. The declarations now name the fit's "
                 f"own seeds {decl['fit']['seeds']} and the reported seeds "
                 f"{decl['fit']['reported_seeds']}: `scripts/calibrate.py` run again gives "
                 "the held-out fit and both residuals.")
        L.append("")
    out_of_sample = (f" and on the seeds the committed tables report {results['reported_seeds']}"
                     " (out of sample: the fit never ran them)" if held_out else "")
    L.append(f"Each declared row at the fitted values, on the fit's seeds {results['seeds']} "
             f"(in-sample){out_of_sample}, with the report's 95 % interval and the residual "
             "against the paper (100 action steps per cell). A cell whose parameter ended at "
             "its bound is marked: it was targeted but not fitted.")
    L.append("")
    L.append("| profile | row | metric | paper | in-sample (95 % CI) | counts | residual | "
             "reported seeds (95 % CI) | counts | residual |")
    L.append("|---|---|---|---|---|---|---|---|---|---|")
    for name, p in decl["profiles"].items():
        r = results["profiles"].get(name)
        if not r:
            continue
        bounds = {(f["corrections"], f["metric"]): f.get("at_bound") for f in r["fits"]}
        for corrections, row in sorted(r["rows"].items(), key=lambda kv: CORRECTIONS.index(kv[0])):
            for metric in ("task", "selection"):
                if (corrections, metric) not in bounds:
                    continue
                target = paper_value(paper, p["paper_column"], corrections, metric)
                a = row[metric]
                label = METRIC_LABEL[metric] + (" (at bound)" if bounds[(corrections, metric)]
                                                else "")
                held = row.get("reported")
                out_cols = "not run | | "
                if not held_out:
                    out_cols = "the same runs: not held out | | "
                elif held:
                    b = held[metric]
                    out_cols = (f"{held['report_' + metric]} | {b[0]}/{b[1]} | "
                                f"{100 * (rate(b) - target):+.1f} pp")
                L.append(f"| {name} | {ROW_LABEL[corrections]} | {label} | "
                         f"{pct(target)} | {row['report_' + metric]} | {a[0]}/{a[1]} | "
                         f"{100 * (rate(a) - target):+.1f} pp | {out_cols} |")
    L.append("")
    L.append("## Set by hand")
    L.append("")
    L.append("A cell named here was read to choose the parameter: the report calls it \"set "
             "from the paper\", not predicted.")
    L.append("")
    L.append("| profile | parameters | value now | cells read to choose it | reason |")
    L.append("|---|---|---|---|---|")
    for name, p in decl["profiles"].items():
        for h in p["set_by_hand"]:
            values = []
            for par in h["parameters"]:
                if "*" in par or ":" in par:
                    continue
                try:
                    values.append(f"{par.split('.', 1)[1]} = {fmt_value(path_get(profiles[name], par))}")
                except (KeyError, TypeError):
                    values.append(f"{par} = ?")
            cells = "; ".join(f"{ROW_LABEL[c['corrections']]}, {METRIC_LABEL[c['metric']]}"
                              for c in h["cells"]) or "none"
            L.append(f"| {name} | {', '.join('`' + x + '`' for x in h['parameters'])} | "
                     f"{', '.join(values) or 'see the profile'} | {cells} | {h['reason']} |")
    L.append("")
    bounds = [(name, b) for name, p in decl["profiles"].items() for b in p.get("bounds", [])]
    if bounds:
        L.append("## Declared bounds")
        L.append("")
        L.append("Properties of a profile the report's rule may combine with the fitted cells "
                 "(a fitted cell lies within the fit's tolerance of the paper's value); the "
                 "report checks each on the run it reports.")
        L.append("")
        L.append("| profile | cell | at least | why |")
        L.append("|---|---|---|---|")
        for name, b in bounds:
            L.append(f"| {name} | {ROW_LABEL[b['cell']['corrections']]}, "
                     f"{METRIC_LABEL[b['cell']['metric']]} | "
                     f"{ROW_LABEL[b['at_least']['corrections']]}, "
                     f"{METRIC_LABEL[b['at_least']['metric']]} | {b['why']} |")
        L.append("")
    L.append("## Everything else is a prediction")
    L.append("")
    L.append("Every cell of the paper's Table 3 not named above (as fitted or as read when a "
             "parameter was set by hand), and every Table 1 and adversarial value, is a "
             "prediction of the profiles: nothing was tuned to it. `replanbench report` shows "
             "each cell's basis (fitted / at bound / set from the paper / predicted) in "
             "`paper_comparison.*`, "
             "beside the published value and the difference with its interval.")
    L.append("")
    L.append("The report's `paper_findings` table evaluates the paper's findings "
             "(configs/calibration.json, \"findings\") on the run it reports and classifies "
             "each by a rule in code (implied by the fit, set from the paper, or predicted); "
             "only the predictions count as evidence.")
    L.append("")
    L.append("## Re-running")
    L.append("")
    L.append("    scripts/calibrate.py                        # the fit (MuJoCo, seeds "
             "100-104, then the reported seeds 0-4); writes the profiles, fit.json, the "
             "at_bound marks, this page")
    L.append("    scripts/calibrate.py --extra-args \"--jobs 4\"  # passed through to "
             "replanbench ablate")
    L.append("    scripts/calibrate.py --dry-run              # prints the fit, writes nothing")
    L.append("    scripts/calibrate.py --render               # this page from fit.json, "
             "without running")
    L.append("    scripts/calibrate.py --check                # exit 1 when this page or the "
             "profiles or the at_bound marks disagree with fit.json")
    L.append("")
    return "\n".join(L)


def check(decl, profiles, paper, results):
    problems = []
    for name, r in results["profiles"].items():
        p = decl["profiles"][name]
        for fr in r["fits"]:
            fit = next(f for f in p["fits"] if f["parameter"] == fr["parameter"]
                       and f["corrections"] == fr["corrections"])
            have = get_param(profiles[name], fit)
            if abs(have - fr["value"]) > 1e-5:
                problems.append(f"{name}: {fit['parameter']} is {have} in {PROFILES}, the fit "
                                f"gave {fr['value']} ({FIT_RESULTS})")
    for name, p in decl["profiles"].items():
        if name not in results["profiles"]:
            problems.append(f"{name}: declared but missing from {FIT_RESULTS}")
            continue
        for fit in p["fits"]:
            fr = next((x for x in results["profiles"][name]["fits"]
                       if x["parameter"] == fit["parameter"]
                       and x["corrections"] == fit["corrections"]), {})
            if fit.get("at_bound") != fr.get("at_bound"):
                problems.append(f"{name}: {fit['parameter']}: at_bound is "
                                f"{fit.get('at_bound')} in {DECLARATIONS}, "
                                f"{fr.get('at_bound')} in {FIT_RESULTS}")
    with open(DOC) as f:
        have_doc = f.read()
    if have_doc != render_doc(decl, profiles, paper, results):
        problems.append(f"{DOC} differs from what scripts/calibrate.py --render writes")
    return problems


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("--binary", default=os.path.join(ROOT, "build", "replanbench"))
    ap.add_argument("--env", default=None, help="mujoco | kinematic (default: the declared env)")
    ap.add_argument("--seeds", type=int, nargs="+", default=None,
                    help="the fit's run seeds (default: the declared seeds, 100-104)")
    ap.add_argument("--reported-seeds", type=int, nargs="+", default=None,
                    help="the seeds the committed tables report, run once per row at the fitted "
                         "values (default: the declared reported_seeds, 0-4)")
    ap.add_argument("--extra-args", default="--jobs 2",
                    help="extra arguments for replanbench ablate (default: --jobs 2)")
    ap.add_argument("--profile", dest="profiles", action="append",
                    help="fit only this profile (repeatable); the others keep fit.json's entry")
    ap.add_argument("--work", default=os.path.join(ROOT, "build", "calibration"),
                    help="evaluation runs, kept so that a restarted fit reuses them")
    ap.add_argument("--fresh", action="store_true",
                    help="forget the kept evaluation runs (after changing the loop or simulator)")
    ap.add_argument("--budget-minutes", type=float, default=None,
                    help="start no new evaluation after this many minutes; rows not reached "
                         "keep their committed values and are reported as not run")
    ap.add_argument("--dry-run", action="store_true", help="print the fit, write nothing")
    ap.add_argument("--refresh-intervals", action="store_true",
                    help="re-read the report's intervals of fit.json's rows from the kept runs "
                         "(after a change to the report's statistics); runs nothing else")
    ap.add_argument("--render", action="store_true", help="write docs/calibration.md only")
    ap.add_argument("--check", action="store_true",
                    help="compare docs/calibration.md and the profiles with fit.json")
    args = ap.parse_args()

    decl = load_json(DECLARATIONS)
    profiles = load_json(PROFILES)
    paper = load_json(PAPER_VALUES)
    try:
        check_declarations(decl, profiles)
    except DeclarationError as e:
        print(f"calibrate: {e}", file=sys.stderr)
        return 2
    args.env = args.env or decl["fit"]["env"]
    args.seeds = args.seeds or decl["fit"]["seeds"]
    args.reported_seeds = args.reported_seeds or decl["fit"]["reported_seeds"]
    if set(args.seeds) & set(args.reported_seeds):
        print(f"calibrate: the fit's seeds {args.seeds} and the reported seeds "
              f"{args.reported_seeds} overlap", file=sys.stderr)
        return 2

    if args.check or args.render:
        results = load_json(FIT_RESULTS)
        if args.render:
            with open(DOC, "w") as f:
                f.write(render_doc(decl, profiles, paper, results))
            print(f"calibrate: wrote {DOC}")
            return 0
        problems = check(decl, profiles, paper, results)
        for p in problems:
            print(f"calibrate --check: {p}", file=sys.stderr)
        if not problems:
            print("calibrate --check: docs/calibration.md and the profiles match fit.json")
        return 1 if problems else 0

    if args.refresh_intervals:
        results = refresh_intervals(args, decl, load_json(FIT_RESULTS))
        with open(FIT_RESULTS, "w") as f:
            json.dump(results, f, indent=2)
            f.write("\n")
        with open(DOC, "w") as f:
            f.write(render_doc(decl, profiles, paper, results))
        print(f"calibrate: refreshed the intervals in {FIT_RESULTS}, wrote {DOC}")
        return 0

    args.previous = load_json(FIT_RESULTS) if os.path.exists(FIT_RESULTS) else {}
    results = run_fit(args, decl, profiles, paper)
    print(f"calibrate: {results['evaluations_run']} runs, {results['wall_s']:.0f} s", flush=True)
    if args.dry_run:
        print(json.dumps(results, indent=2))
        return 0
    with open(PROFILES, "w") as f:
        json.dump(profiles, f, indent=2)
        f.write("\n")
    os.makedirs(os.path.dirname(FIT_RESULTS), exist_ok=True)
    with open(FIT_RESULTS, "w") as f:
        json.dump(results, f, indent=2)
        f.write("\n")
    mark_bounds(decl, results)
    write_declarations(decl)
    with open(DOC, "w") as f:
        f.write(render_doc(decl, profiles, paper, results))
    print(f"calibrate: wrote {PROFILES}, {FIT_RESULTS}, {DECLARATIONS}, {DOC}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
