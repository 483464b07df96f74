#!/usr/bin/env python3
"""Largest change between two sets of golden outputs (see ../cli_golden.rs).

    python3 diff_golden.py OLD_DIR NEW_DIR

For every NAME.json / NAME.csv in OLD_DIR, compares each number with the one at the same place
in NEW_DIR and prints, per file, the number of values that differ, the largest absolute change
and the largest change relative to max(|old|, |new|, 1e-300); for CSV files also the largest change
relative to the largest magnitude in its column (the scale of that quantity over the plan, so a
torque that passes through zero is not judged by its rounding noise), per quantity (q, qd, qdd,
tau, x, y, z). Exit 1 if the structure differs (another key, list length or non-numeric value).
"""
import csv
import json
import os
import sys


def walk(a, b, path, out):
    if isinstance(a, dict) and isinstance(b, dict):
        if list(a) != list(b):
            raise ValueError(f"{path}: keys differ: {sorted(set(a) ^ set(b))}")
        for k in a:
            walk(a[k], b[k], f"{path}.{k}", out)
    elif isinstance(a, list) and isinstance(b, list):
        if len(a) != len(b):
            raise ValueError(f"{path}: length {len(a)} vs {len(b)}")
        for i, (x, y) in enumerate(zip(a, b)):
            walk(x, y, f"{path}[{i}]", out)
    elif isinstance(a, (int, float)) and isinstance(b, (int, float)) and not isinstance(a, bool):
        out.append((path, float(a), float(b)))
    elif a != b:
        raise ValueError(f"{path}: {a!r} vs {b!r}")


def rows(path):
    with open(path) as f:
        r = list(csv.reader(f))
    header, body = r[0], r[1:]
    return {h: [float(row[i]) for row in body] for i, h in enumerate(header)}


def main(old, new):
    bad = 0
    for name in sorted(os.listdir(old)):
        if not name.endswith((".json", ".csv")):
            continue
        a_path, b_path = os.path.join(old, name), os.path.join(new, name)
        try:
            if name.endswith(".json"):
                a, b = json.load(open(a_path)), json.load(open(b_path))
            else:
                a, b = rows(a_path), rows(b_path)
            vals = []
            walk(a, b, name, vals)
        except (ValueError, OSError) as e:
            print(f"{name}: STRUCTURE {e}")
            bad = 1
            continue
        diffs = [(p, x, y) for p, x, y in vals if x != y]
        if not diffs:
            print(f"{name}: identical ({len(vals)} numbers)")
            continue
        rel = max(diffs, key=lambda d: abs(d[1] - d[2]) / max(abs(d[1]), abs(d[2]), 1e-300))
        ab = max(diffs, key=lambda d: abs(d[1] - d[2]))
        r = abs(rel[1] - rel[2]) / max(abs(rel[1]), abs(rel[2]), 1e-300)
        print(f"{name}: {len(diffs)}/{len(vals)} numbers differ; max abs {abs(ab[1] - ab[2]):.3e} at {ab[0]}; "
              f"max rel {r:.3e} at {rel[0]} ({rel[1]!r} -> {rel[2]!r})")
        if name.endswith(".csv"):
            worst = {}
            for col in a:
                scale = max(abs(x) for x in a[col]) or 1.0
                d = max(abs(x - y) for x, y in zip(a[col], b[col]))
                fam = col.rstrip("0123456789")
                worst[fam] = max(worst.get(fam, 0.0), d / scale)
            print("    relative to the column's scale: " + ", ".join(f"{k} {v:.1e}" for k, v in worst.items()))
    return bad


if __name__ == "__main__":
    if len(sys.argv) != 3:
        sys.exit(__doc__)
    sys.exit(main(sys.argv[1], sys.argv[2]))
