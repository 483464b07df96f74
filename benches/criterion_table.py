#!/usr/bin/env python3
"""Print the latest criterion results as a Markdown table: one row per benchmark group, one
column per function/parameter (robot), criterion's median estimate of the time per iteration.

    python3 benches/criterion_table.py [CRITERION_DIR] [GROUP ...]

CRITERION_DIR defaults to target/criterion (next to this repository's Cargo.toml); with no
GROUP, every group found is printed. Reads each `<group>/<id>/new/estimates.json`, i.e. the
last run of each benchmark.
"""

import json
import os
import sys


def fmt(ns):
    if ns >= 1e6:
        return f"{ns / 1e6:.3g} ms"
    if ns >= 1e3:
        return f"{ns / 1e3:.3g} µs"
    return f"{ns:.3g} ns"


def main():
    args = sys.argv[1:]
    here = os.path.dirname(os.path.abspath(__file__))
    root = os.path.join(here, "..", "target", "criterion")
    if args and os.path.isdir(args[0]):
        root, args = args[0], args[1:]
    rows, cols = {}, []
    for dirpath, _, files in os.walk(root):
        if os.path.basename(dirpath) != "new" or "benchmark.json" not in files:
            continue
        b = json.load(open(os.path.join(dirpath, "benchmark.json")))
        e = json.load(open(os.path.join(dirpath, "estimates.json")))
        group = b["group_id"]
        col = b.get("value_str") or b.get("function_id") or ""
        if args and group not in args:
            continue
        rows.setdefault(group, {})[col] = e["median"]["point_estimate"]
        if col not in cols:
            cols.append(col)
    order = {c: i for i, c in enumerate(["sawyer", "ur5", "chain3", "chain6", "chain12", "chain16"])}
    cols.sort(key=lambda c: (order.get(c, 99), c))
    groups = args or sorted(rows)
    print("| op | " + " | ".join(cols) + " |")
    print("|---|" + "---:|" * len(cols))
    for g in groups:
        if g in rows:
            print(f"| {g} | " + " | ".join(fmt(rows[g][c]) if c in rows[g] else "" for c in cols) + " |")


if __name__ == "__main__":
    main()
