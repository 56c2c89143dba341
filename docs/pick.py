#!/usr/bin/env python3
"""Replays ways of picking the best IRL iteration on a sweep's iterations.csv.

`pedirl sweep collect` writes iterations.csv for tasks run with
`iteration_fidelity = true`: every iteration with what the pick saw of it
(its held-out walk score, path shape, log-likelihood, speed KS) and what it
would have delivered (its policy against the real traces, and the fidelity
criteria it misses). This script applies each pick rule below to every run,
as the run would have (iteration by iteration, keeping only the best so
far), and counts the runs whose pick meets every criterion, next to the
runs in which some iteration does (the most any pick could deliver).

    python3 docs/pick.py docs/sweeps/iteration-fidelity-result/iterations.csv

The first rule is the defaults' (docs/irl.md, change 20), the second the
defaults' before it (change 19); the script checks that one of the rules
picks the iteration each run picked, and names it. It ends with what the
defaults' rule delivers on each recording (min / median / max over the
runs), the numbers of a sweep run with the defaults. Only the standard
library.
"""

import csv
import statistics
import sys
from collections import defaultdict

TOLERANCE = 0.01  # irl.walk_score_tolerance of the defaults
TOLERANCES = [0.0, 0.005, 0.01, 0.015, 0.02, 0.03]  # tried in place of it
# What a pick delivers, the columns of iterations.csv against the real traces.
MEASURES = ["success", "route", "length_ratio", "speed_ratio", "time_ratio", "speed_ks", "clear_steps", "procrustes",
            "procrustes_baseline"]


def number(text):
    return float(text) if text not in ("", None) else None


def read(path):
    runs = defaultdict(list)
    with open(path, newline="") as f:
        for row in csv.DictReader(f):
            it = {
                "measures": {k: number(row[k]) for k in MEASURES},
                "iteration": int(row["iteration"]),
                "picked": row["picked"] == "true",
                "walk": number(row["holdout_walk_score"]),
                "shape": number(row["holdout_procrustes"]),
                "ll": number(row["holdout_log_likelihood"]),
                "ks": number(row["holdout_speed_ks"]),
                "gradient": float(row["gradient_norm"]),
                "failed": [c for c in row["criteria_failed"].split(";") if c],
                "task": row["task"],
                "seed": int(row["seed"]),
            }
            runs[row["name"]].append(it)
    for its in runs.values():
        its.sort(key=lambda it: it["iteration"])
    return runs


def sequential(its, score, preference, tolerance):
    """The run's own way: an iteration replaces the best so far if its score
    is higher by more than `tolerance`, or if it is within `tolerance` of the
    highest score so far and preferred (ties: the higher score, then the
    smaller gradient norm)."""
    best, top = None, float("-inf")
    for it in its:
        s = score(it)
        if s is None:
            continue
        top = max(top, s)
        if best is None:
            best = it
            continue
        b = score(best)
        p, bp = preference(it), preference(best)
        outranks = s > b or (s == b and it["gradient"] < best["gradient"])
        if s > b + tolerance or (s >= top - tolerance and (p > bp or (p == bp and outranks))):
            best = it
    return best


def minus(value):
    return float("-inf") if value is None else -value


def or_low(value):
    return float("-inf") if value is None else value


def walk(it):
    return it["walk"]


def walk_times_speed(it):
    if it["walk"] is None:
        return None
    return it["walk"] * (1.0 - it["ks"]) if it["ks"] is not None else it["walk"]


def smoothed(its, width):
    """The walk score averaged over `width` iterations ending at each one."""
    out = []
    for i, it in enumerate(its):
        window = [w["walk"] for w in its[max(0, i - width + 1) : i + 1] if w["walk"] is not None]
        out.append(dict(it, walk=sum(window) / len(window) if window else None))
    return out


RULES = {
    "defaults: walk score over 3 iterations, ties within 0.01 to the held-out shape": lambda its: sequential(
        smoothed(its, 3), walk, lambda it: minus(it["shape"]), TOLERANCE
    ),
    "change 19: each iteration's own walk score, ties to the held-out shape": lambda its: sequential(
        its, walk, lambda it: minus(it["shape"]), TOLERANCE
    ),
    "ties to the held-out speed KS": lambda its: sequential(its, walk, lambda it: minus(it["ks"]), TOLERANCE),
    "ties to the held-out log-likelihood": lambda its: sequential(its, walk, lambda it: or_low(it["ll"]), TOLERANCE),
    "ties to the later iteration": lambda its: sequential(its, walk, lambda it: it["iteration"], TOLERANCE),
    "walk score times 1 - held-out speed KS, ties to the shape": lambda its: sequential(
        its, walk_times_speed, lambda it: minus(it["shape"]), TOLERANCE
    ),
    "the exact highest walk score": lambda its: sequential(its, walk, lambda it: 0.0, 0.0),
    "the last iteration": lambda its: its[-1],
}


def main(path):
    runs = read(path)
    tasks = sorted({its[0]["task"] for its in runs.values()})
    meets = lambda it: it is not None and not it["failed"]
    # The rule the runs were made with (the defaults', change 19's or one
    # tried with --set) must be among these, and pick what each run picked.
    own = next((rule for rule, pick in RULES.items() if all(pick(its)["picked"] for its in runs.values())), None)
    if own is None:
        sys.exit("none of the rules picks what every run picked")
    print(f"{len(runs)} runs, {len(tasks)} recordings, picked by '{own}'; runs whose pick meets every criterion:\n")
    header = "| rule | all | " + " | ".join(tasks) + " |"
    print(header)
    print("|---" * (len(tasks) + 2) + "|")
    rows = dict(RULES)
    rows["some iteration (the most a pick can deliver)"] = lambda its: next((it for it in its if meets(it)), None)
    for rule, pick in rows.items():
        per = defaultdict(lambda: [0, 0])
        for its in runs.values():
            per[its[0]["task"]][0] += meets(pick(its))
            per[its[0]["task"]][1] += 1
        total = sum(v[0] for v in per.values())
        cells = " | ".join(f"{per[t][0]}/{per[t][1]}" for t in tasks)
        print(f"| {rule} | {total}/{len(runs)} | {cells} |")
    # Every criterion is a pass or a miss; how close the picks come to the
    # people's paths is not, and a rule can trade it for another criterion.
    print("\nHow close in shape each rule's picks walk: the Procrustes distance to the nearest real path over the "
          "baseline's, median (mean) over the runs; and the picks among iterations 0-5:\n")
    print("| rule | Procrustes / baseline's | picks of iterations 0-5 |")
    print("|---|---|---|")
    for rule, pick in RULES.items():
        picks = [pick(its) for its in runs.values()]
        ratios = [p["measures"]["procrustes"] / p["measures"]["procrustes_baseline"] for p in picks
                  if p["measures"]["procrustes"] is not None and p["measures"]["procrustes_baseline"]]
        early = sum(p["iteration"] <= 5 for p in picks)
        print(f"| {rule} | {statistics.median(ratios):.3f} ({statistics.mean(ratios):.3f}) | {early} |")
    print("\nThe tolerance within which walk scores tie, by what breaks the ties (runs meeting every criterion):\n")
    breakers = {
        "held-out shape": lambda it: minus(it["shape"]),
        "held-out log-likelihood": lambda it: or_low(it["ll"]),
        "later iteration": lambda it: it["iteration"],
    }
    print("| tolerance | " + " | ".join(breakers) + " |")
    print("|---" * (len(breakers) + 1) + "|")
    for tolerance in TOLERANCES:
        cells = [sum(meets(sequential(its, walk, b, tolerance)) for its in runs.values()) for b in breakers.values()]
        print(f"| {tolerance} | " + " | ".join(f"{c}/{len(runs)}" for c in cells) + " |")
    shares = [sum(meets(it) for it in its) / len(its) for its in runs.values()]
    print(f"\nIterations meeting every criterion, share per run: median {statistics.median(shares):.2f}, "
          f"min {min(shares):.2f}, max {max(shares):.2f}")
    misses = defaultdict(int)
    for its in runs.values():
        picked = next(it for it in its if it["picked"])
        for c in picked["failed"]:
            misses[c] += 1
    print("Criteria the defaults' picks miss:", dict(sorted(misses.items())) or "none")
    print("\nRuns whose pick misses while some iteration meets every criterion (the runs' own picks):")
    for name, its in sorted(runs.items()):
        picked = next(it for it in its if it["picked"])
        good = [it["iteration"] for it in its if meets(it)]
        if not meets(picked) and good:
            print(f"  {name}: picked {picked['iteration']} (misses {';'.join(picked['failed'])}); "
                  f"every criterion at {good}")


    default = next(iter(RULES.values()))
    print("\nWhat the defaults' rule picks, per recording: min / median / max over the runs\n")
    print("| recording | every criterion | " + " | ".join(MEASURES) + " |")
    print("|---" * (len(MEASURES) + 2) + "|")
    for task in tasks:
        picks = [default(its) for its in runs.values() if its[0]["task"] == task]
        cells = []
        for m in MEASURES:
            values = sorted(p["measures"][m] for p in picks if p["measures"][m] is not None)
            cells.append(f"{values[0]:.3g} / {statistics.median(values):.3g} / {values[-1]:.3g}" if values else "")
        print(f"| {task} | {sum(meets(p) for p in picks)}/{len(picks)} | " + " | ".join(cells) + " |")


if __name__ == "__main__":
    if len(sys.argv) != 2:
        sys.exit(__doc__)
    main(sys.argv[1])
