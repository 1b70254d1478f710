#!/usr/bin/env python3
"""Runs `interrap plan DOMAIN PROBLEM --verify --timeout T` on every problem of an HDDL suite and writes
the per-domain table of bench/planner/README.md: problems solved, IPC score, slowest solved time, longest
plan, beside the anchors' scores read from the suite's README.md.

    bench/planner/ipc_table.py --interrap build/cli/interrap --data ../shared/data/hddl --timeout 10

A problem counts as solved when the planner exits 0 and says the plan was verified (the independent
verifier of planner/plan_verifier.h). Its IPC 2020 score is 1 within 1 s, else 1 - log(t)/log(1800), t
the wall time of the whole process as measured here. Problems run `--jobs` at a time (at most 2 on the
2-core VM the README names, so that timing stays honest); a process still running at limit + 5 s is
killed and counted as unsolved. `--per-problem FILE` keeps one CSV row per problem.
"""

import argparse
import csv
import math
import os
import re
import subprocess
import sys
import time
from concurrent.futures import ThreadPoolExecutor


def problems_of(folder):
    """(domain file, problem file) pairs of one suite folder: one domain.hddl, or pfileNN-domain.hddl
    beside each pfileNN.hddl."""
    files = sorted(f for f in os.listdir(folder) if f.endswith(".hddl"))
    pairs = []
    if "domain.hddl" in files:
        for f in files:
            if f != "domain.hddl" and not f.endswith("-domain.hddl"):
                pairs.append((os.path.join(folder, "domain.hddl"), os.path.join(folder, f)))
        return pairs
    for f in files:
        if f.endswith("-domain.hddl"):
            problem = f[: -len("-domain.hddl")] + ".hddl"
            if problem in files:
                pairs.append((os.path.join(folder, f), os.path.join(folder, problem)))
    return pairs


def anchors_of(readme):
    """{folder: [cells after 'problems']} and the anchor column names, from the suite's README table."""
    names, rows = [], {}
    if not os.path.exists(readme):
        return names, rows
    for line in open(readme, encoding="utf-8"):
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if len(cells) < 3 or not line.startswith("|"):
            continue
        if cells[0] == "folder":
            names = cells[2:]
        elif not set(cells[0]) <= set("-: "):
            rows[cells[0]] = cells[2:]
    return names, rows


def score(seconds):
    return 1.0 if seconds <= 1.0 else max(0.0, 1.0 - math.log(seconds) / math.log(1800.0))


SUMMARY = re.compile(r"solved, (\d+) actions")


def run_one(interrap, domain, problem, timeout, extra):
    command = [interrap, "plan", domain, problem, "--verify", "--timeout", str(timeout)] + extra
    start = time.monotonic()
    try:
        done = subprocess.run(command, capture_output=True, text=True, timeout=timeout + 5)
        seconds = time.monotonic() - start
        rc, err = done.returncode, done.stderr
    except subprocess.TimeoutExpired:
        seconds, rc, err = time.monotonic() - start, -9, "killed at limit + 5 s"
    last = err.strip().splitlines()[-1] if err.strip() else ""
    match = SUMMARY.search(last)
    solved = rc == 0 and match is not None and "verified" in last
    status = "solved" if solved else ("crash" if rc not in (0, 1, 2) else last.split(":")[1].strip()
                                      if last.startswith("interrap plan:") else "rc %d" % rc)
    return {
        "domain": os.path.basename(os.path.dirname(problem)),
        "problem": os.path.basename(problem),
        "solved": solved,
        "seconds": seconds,
        "length": int(match.group(1)) if solved else 0,
        "status": status,
        "message": last,
    }


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--interrap", default="build/cli/interrap")
    parser.add_argument("--data", default="../shared/data/hddl")
    parser.add_argument("--timeout", type=float, default=10.0)
    parser.add_argument("--jobs", type=int, default=1)
    parser.add_argument("--domains", nargs="*", help="folders to run (default: every folder)")
    parser.add_argument("--first", type=int, default=0, help="run only the first N problems of each folder")
    parser.add_argument("--per-problem", help="write one CSV row per problem here")
    parser.add_argument("--extra", nargs=argparse.REMAINDER, default=[], help="more options for interrap plan")
    args = parser.parse_args()

    folders = sorted(d for d in os.listdir(args.data) if os.path.isdir(os.path.join(args.data, d)))
    if args.domains:
        folders = [d for d in folders if d in args.domains]
    jobs = []
    for folder in folders:
        pairs = problems_of(os.path.join(args.data, folder))
        if args.first:
            pairs = pairs[: args.first]
        jobs += pairs
    with ThreadPoolExecutor(max_workers=max(1, args.jobs)) as pool:
        results = list(pool.map(lambda p: run_one(args.interrap, p[0], p[1], args.timeout, args.extra), jobs))

    if args.per_problem:
        with open(args.per_problem, "w", newline="") as f:
            writer = csv.DictWriter(f, fieldnames=list(results[0].keys()))
            writer.writeheader()
            writer.writerows(results)

    anchor_names, anchors = anchors_of(os.path.join(args.data, "README.md"))
    header = ["domain", "problems", "solved", "IPC score", "slowest solved (s)", "longest plan",
              "over limit + 0.5 s", "'no plan exists'", "crashes"] + anchor_names
    print("| " + " | ".join(header) + " |")
    print("| --- | " + " | ".join("---:" for _ in header[1:]) + " |")
    total = {"problems": 0, "solved": 0, "score": 0.0, "over": 0, "none": 0, "crash": 0}
    for folder in folders:
        rows = [r for r in results if r["domain"] == folder]
        solved = [r for r in rows if r["solved"]]
        points = sum(score(r["seconds"]) for r in solved)
        over = sum(1 for r in rows if r["seconds"] > args.timeout + 0.5)
        none = sum(1 for r in rows if r["status"] == "no plan exists")
        crash = sum(1 for r in rows if r["status"] == "crash")
        slowest = max((r["seconds"] for r in solved), default=0.0)
        longest = max((r["length"] for r in solved), default=0)
        cells = [folder, str(len(rows)), str(len(solved)), "%.1f" % points, "%.2f" % slowest if solved else "",
                 str(longest) if solved else "", str(over), str(none), str(crash)]
        cells += anchors.get(folder, [""] * len(anchor_names))[: len(anchor_names)]
        print("| " + " | ".join(cells) + " |")
        total["problems"] += len(rows)
        total["solved"] += len(solved)
        total["score"] += points
        total["over"] += over
        total["none"] += none
        total["crash"] += crash
    cells = ["**all %d**" % len(folders), str(total["problems"]), str(total["solved"]),
             "**%.1f**" % total["score"], "", "", str(total["over"]), str(total["none"]), str(total["crash"])]
    if len(folders) == len(anchors) - ("these 13" in anchors):
        cells += anchors.get("these 13", [])[: len(anchor_names)]
    print("| " + " | ".join(cells) + " |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
