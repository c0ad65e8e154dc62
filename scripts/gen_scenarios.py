#!/usr/bin/env python3
"""Generates the scenario library under scenarios/ (table1, table3, adversarial).

Deterministic: the same script writes the same files (seeded random.Random, sorted keys).
Run from the repository root:  python3 scripts/gen_scenarios.py [--check]
With --check it writes nothing and exits 1 when a committed file differs from what it would
write (used by the loop tests' consistency check and by CI).
"""
import argparse
import json
import pathlib
import random
import sys

SCHEMA = "replanbench.scenario/1"
ROOT = pathlib.Path(__file__).resolve().parent.parent / "scenarios"

# instruction-frame axes (common/pose.h): Left = +x, Right = -x, Up = +y, Down = -y
DIRECTIONS = {"left": ("x", 1), "right": ("x", -1), "up": ("y", 1), "down": ("y", -1)}
# Each arm is told to move along the free length of the piece it holds (models/make_cell.py):
# the left arm holds extrusion_300 lying along y_W = x_I (left/right), the right arm holds
# extrusion_200 standing along z_W = y_I (up/down). Across the profile a 40 mm piece offers no
# travel (the judge's range along that axis is empty), so such an instruction is unachievable.
ARM_DIRECTIONS = {"left": ("left", "right"), "right": ("up", "down")}
MIN_FRACTION = 0.10  # the prompt's "at least 10 percent of the total travel range"

PHRASES = {
    "left": ["Move a little more to the left", "Shift the {arm} slightly to the left",
             "A bit further to the left", "Slide the grip a little to the left",
             "Go a touch more to the left", "Move the {arm} hand left a bit"],
    "right": ["Move a little more to the right", "Shift the {arm} slightly to the right",
              "A bit further to the right", "Slide the grip a little to the right",
              "Go a touch more to the right", "Move the {arm} hand right a bit"],
    "up": ["Raise the {arm} a bit higher", "A little higher, please", "Move it up slightly",
           "Lift the grip a touch", "Go up a bit", "Raise it a little",
           "Hold it a bit higher up", "Slide your hand up a little"],
    "down": ["A touch lower", "Lower the {arm} a little", "Move it down a bit",
             "Bring the grip down slightly", "A little lower, please",
             "Bring the {arm} hand down a bit", "Hold it a bit further down",
             "Slide your hand down a little"],
}

TOOLS = ["driver_2", "driver_2_5", "driver_3", "driver_4", "driver_5", "driver_6"]
TOOL_WORDS = {"driver_2": "2 mm", "driver_2_5": "2.5 mm", "driver_3": "3 mm", "driver_4": "4 mm",
              "driver_5": "5 mm", "driver_6": "6 mm"}
TOOL_INITIAL = ["Take the {size} hex driver", "Hand me the {size} hex driver, please",
                "I need the {size} hex driver", "Pass me the driver with the {size} bit"]
TOOL_BIGGER = ["Take a bigger one", "That one is too small, a bigger one please",
               "I need a larger bit"]
TOOL_SMALLER = ["Take a smaller one", "That one is too big, a smaller one please",
                "I need a smaller bit"]

# keyframes of models/cell.xml (models/keyframes.xml); the tool stand is on the robot's right
KEYFRAME = {"fixation": {"left": "fixation", "right": "fixation"},
            "tools": {"left": "tools", "right": "tools"}}
TOOL_ARM = "right"
TASK_DONE = {"instruction": "Task Done"}


def fixation_step(direction, arm, rng):
    axis, sign = DIRECTIONS[direction]
    text = rng.choice(PHRASES[direction]).format(arm=arm)
    return {"instruction": text,
            "expect": {"axis": axis, "sign": sign, "min_fraction": MIN_FRACTION}}


def scenario(sid, task, arm, seed, steps, description, **extra):
    s = {"schema": SCHEMA, "id": sid, "description": description, "task": task,
         "start_keyframe": KEYFRAME[task][arm], "arm": arm, "seed": seed,
         "steps": steps + [TASK_DONE]}
    s.update(extra)
    return s


def table1():
    rng = random.Random(101)
    out = {}
    # object fixation, position adjustment along the held piece: 20 trials, 10 per arm, 5 per
    # direction (left arm: left/right; right arm: up/down)
    for i in range(20):
        arm = "left" if i % 2 == 0 else "right"
        direction = ARM_DIRECTIONS[arm][(i // 2) % 2]
        sid = f"table1_fixation_{i + 1:02d}"
        out[f"table1/fixation_{i + 1:02d}.json"] = scenario(
            sid, "fixation", arm, 1100 + i, [fixation_step(direction, arm, rng)],
            f"Table 1, object fixation, position adjustment ({direction}), {arm} arm")
    # tool preparation: initial selection then corrective selection, 10 trials
    for i in range(10):
        first = rng.choice(TOOLS[1:-1])
        k = TOOLS.index(first)
        bigger = (i % 2 == 0)
        first_step = {"instruction": rng.choice(TOOL_INITIAL).format(size=TOOL_WORDS[first]),
                      "expect": {"tool": first}}
        corrective = {"instruction": rng.choice(TOOL_BIGGER if bigger else TOOL_SMALLER),
                      "expect": {"relation": "bigger" if bigger else "smaller"}}
        assert 0 < k < len(TOOLS) - 1
        sid = f"table1_tools_{i + 1:02d}"
        out[f"table1/tools_{i + 1:02d}.json"] = scenario(
            sid, "tools", TOOL_ARM, 1200 + i, [first_step, corrective],
            "Table 1, tool preparation, initial selection then corrective selection "
            f"({'bigger' if bigger else 'smaller'})")
    return out


def direction_sequence(rng, arm, n=5):
    """n directions along the arm's piece using both of its directions, keeping the net offset
    within one step of the start grasp (so the candidates on the piece are not exhausted)."""
    while True:
        seq = [rng.choice(ARM_DIRECTIONS[arm]) for _ in range(n)]
        if len(set(seq)) < 2:
            continue
        net = {"x": 0, "y": 0}
        ok = True
        for d in seq:
            axis, sign = DIRECTIONS[d]
            net[axis] += sign
            if abs(net[axis]) > 1:
                ok = False
        if ok:
            return seq


def table3():
    rng = random.Random(303)
    out = {}
    for i in range(20):
        arm = "left" if i < 10 else "right"
        seq = direction_sequence(rng, arm)
        steps = [fixation_step(d, arm, rng) for d in seq]
        sid = f"table3_trial_{i + 1:02d}"
        out[f"table3/trial_{i + 1:02d}.json"] = scenario(
            sid, "fixation", arm, 3000 + i, steps,
            f"Table 3, five consecutive spatial adjustments ({', '.join(seq)}), {arm} arm")
    return out


def adversarial():
    rng = random.Random(505)
    out = {}
    # internal: a selection contradicting the instruction is put before the internal checker
    internal = [("fixation", "opposite_selection")] * 6 + [("fixation", "too_small_selection")] * 2
    internal += [("tools", "wrong_tool")] * 2
    external = [("fixation", "no_execution")] * 4 + [("fixation", "opposite_execution")] * 4
    external += [("tools", "no_execution"), ("tools", "wrong_tool")]
    for check, cases in (("internal", internal), ("external", external)):
        for i, (task, inject) in enumerate(cases):
            sid = f"adversarial_{check}_{i + 1:02d}"
            seed = (5100 if check == "internal" else 5200) + i
            if task == "fixation":
                arm = "left" if i % 2 == 0 else "right"
                direction = ARM_DIRECTIONS[arm][(i // 2) % 2]
                steps = [fixation_step(direction, arm, rng)]
                what = f"{inject} on '{direction}', {arm} arm"
            else:
                arm = TOOL_ARM
                tool = rng.choice(TOOLS)
                steps = [{"instruction": rng.choice(TOOL_INITIAL).format(size=TOOL_WORDS[tool]),
                          "expect": {"tool": tool}}]
                what = f"{inject} for {tool}"
            out[f"adversarial/{check}_{i + 1:02d}.json"] = scenario(
                sid, task, arm, seed, steps,
                f"Adversarial {check} case: {what}; the checker should answer NO",
                adversarial={"check": check, "inject": inject})
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--check", action="store_true", help="compare instead of writing")
    args = ap.parse_args()
    files = {**table1(), **table3(), **adversarial()}
    stale = []
    for rel, data in sorted(files.items()):
        text = json.dumps(data, indent=2, sort_keys=False) + "\n"
        path = ROOT / rel
        if args.check:
            if not path.exists() or path.read_text() != text:
                stale.append(rel)
            continue
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(text)
    if args.check:
        if stale:
            print("stale scenario files (run scripts/gen_scenarios.py):", *stale, sep="\n  ")
            return 1
        print(f"{len(files)} scenario files up to date")
        return 0
    print(f"wrote {len(files)} scenario files under {ROOT}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
