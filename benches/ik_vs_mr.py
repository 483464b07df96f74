#!/usr/bin/env python3
"""poe's IK against modern_robotics.IKinSpace on the same 10 000 Sawyer targets.

Usage:
    cargo run --release -p poe-benches --bin ik_sweep -- --dump /tmp/ik_targets.json
    python3 benches/ik_vs_mr.py /tmp/ik_targets.json [--count N] [--restarts R] [--seed S]

The JSON holds the Sawyer's space screw axes (Slist, (ω, v) columns as in MR), its tool home
pose M, the joint limits, the seeded joint vectors (uniform within the limits) and their FK
poses T_sd, plus poe's own success rate and mean time on them (from `ik_sweep`, which solves
every target from θ = 0 with `IkOptions::default()`: ε_ω = ε_v = 1e-6, restarts, limits).

MR is run as shipped: `IKinSpace(Slist, M, T, θ0 = 0, eomg = 1e-6, ev = 1e-6)`, undamped
pseudo-inverse Newton (numpy pinv), no step clamp, no limits, and `maxiterations = 20`
hard-coded. Reported per solve:
  - `mr_flag`: MR's own success flag (‖ω_s‖ ≤ eomg and ‖v_s‖ ≤ ev, the space twist; ‖v_s‖ is
    the velocity of the point at the origin of {s}, not the position error);
  - `pose_ok`: the pose error computed like poe's sweep: ‖p − p_d‖ ≤ 1e-6 m and rotation angle
    ≤ 1e-6 rad (a converged MR solution can pass one test and not the other);
  - `success`: MR flag, pose_ok, and within the joint limits after moving each joint by whole
    turns (2π) into its range where possible (this leaves the pose unchanged, so it is the
    fairest reading of an MR answer; poe does the same internally).
Times are wall-clock per call (time.perf_counter), Python + numpy, single thread.

`--restarts R` (default 0) additionally retries every failure from up to R seeds drawn
uniformly within the limits (numpy default_rng(--seed)), i.e. MR with the same restart budget
poe uses (20); it is slow (every failed attempt runs all 20 iterations).
"""

import argparse
import json
import math
import sys
import time
import warnings

import numpy as np

try:
    import modern_robotics as mr
except ImportError:  # pragma: no cover
    sys.exit("modern_robotics is not installed: pip install modern_robotics")


def rotation_angle(r):
    """Rotation angle of R in [0, π], as atan2 of the skew and trace parts (accurate near 0)."""
    s = 0.5 * math.sqrt((r[2, 1] - r[1, 2]) ** 2 + (r[0, 2] - r[2, 0]) ** 2 + (r[1, 0] - r[0, 1]) ** 2)
    c = 0.5 * (np.trace(r) - 1.0)
    return math.atan2(s, c)


def wrap_into_limits(theta, lower, upper):
    """Each joint moved by whole turns into [lower, upper] where possible; None if one cannot be."""
    out = np.array(theta, dtype=float)
    for i, (x, lo, hi) in enumerate(zip(out, lower, upper)):
        if lo <= x <= hi:
            continue
        if not (math.isfinite(lo) and math.isfinite(hi)):
            return None
        y = x - 2.0 * math.pi * math.floor((x - lo) / (2.0 * math.pi))
        if y > hi:
            return None
        out[i] = y
    return out


def check(slist, m, t, theta, lower, upper, eps_v, eps_w):
    if theta is None or not np.all(np.isfinite(theta)):
        return False, math.inf, math.inf, None
    tt = mr.FKinSpace(m, slist, theta)
    ev = float(np.linalg.norm(tt[:3, 3] - t[:3, 3]))
    ew = rotation_angle(tt[:3, :3].T @ t[:3, :3])
    wrapped = wrap_into_limits(theta, lower, upper)
    return ev <= eps_v and ew <= eps_w, ev, ew, wrapped


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("targets", help="JSON written by `ik_sweep --dump`")
    ap.add_argument("--count", type=int, default=None, help="use the first N targets (default all)")
    ap.add_argument("--restarts", type=int, default=0, help="random restarts within limits after a failure")
    ap.add_argument("--seed", type=int, default=1, help="seed of the restart generator")
    args = ap.parse_args()

    with open(args.targets) as f:
        d = json.load(f)
    slist = np.array(d["slist"], dtype=float).T  # 6 × n, columns (ω, v)
    m = np.array(d["m"], dtype=float).reshape(4, 4)
    lower = np.array(d["lower"], dtype=float)
    upper = np.array(d["upper"], dtype=float)
    eps_w, eps_v = float(d["eps_omega"]), float(d["eps_v"])
    targets = [np.array(t, dtype=float).reshape(4, 4) for t in d["targets"]]
    if args.count is not None:
        targets = targets[: args.count]
    n = slist.shape[1]
    zero = np.zeros(n)
    rng = np.random.default_rng(args.seed)
    lo_r = np.where(np.isfinite(lower), lower, -math.pi)
    hi_r = np.where(np.isfinite(upper), upper, math.pi)

    # Sanity: the targets are the FK of the stored joints in MR's FK too.
    q0 = np.array(d["joints"][0], dtype=float)
    dev = np.abs(mr.FKinSpace(m, slist, q0) - targets[0]).max()
    if dev > 1e-9:
        sys.exit(f"MR's FKinSpace disagrees with the dumped target 0 by {dev}: wrong model?")

    count = len(targets)
    times, mr_flag, pose_ok, success, nan = [], 0, 0, 0, 0
    times_r, success_r, attempts_r = [], 0, 0
    with warnings.catch_warnings(), np.errstate(all="ignore"):
        warnings.simplefilter("ignore")
        for t in targets:
            t0 = time.perf_counter()
            theta, flag = mr.IKinSpace(slist, m, t, zero, eps_w, eps_v)
            dt = time.perf_counter() - t0
            times.append(dt)
            ok_pose, ev, ew, wrapped = check(slist, m, t, theta, lower, upper, eps_v, eps_w)
            if not np.all(np.isfinite(theta)):
                nan += 1
            mr_flag += bool(flag)
            pose_ok += ok_pose
            ok = bool(flag) and ok_pose and wrapped is not None
            success += ok
            if args.restarts > 0:
                total, k = dt, 0
                while not ok and k < args.restarts:
                    k += 1
                    seed = rng.uniform(lo_r, hi_r)
                    t0 = time.perf_counter()
                    theta, flag = mr.IKinSpace(slist, m, t, seed, eps_w, eps_v)
                    total += time.perf_counter() - t0
                    ok_pose, ev, ew, wrapped = check(slist, m, t, theta, lower, upper, eps_v, eps_w)
                    ok = bool(flag) and ok_pose and wrapped is not None
                times_r.append(total)
                success_r += ok
                attempts_r += 1 + k

    def stats(ts):
        a = np.sort(np.array(ts)) * 1e6
        return a.mean(), a[int(round((len(a) - 1) * 0.5))], a[int(round((len(a) - 1) * 0.99))]

    mean, p50, p99 = stats(times)
    print(f"targets {count}")
    print(f"modern_robotics {getattr(mr, '__version__', 'unknown')}, numpy {np.__version__}")
    print("mr IKinSpace from theta = 0, eomg = ev = 1e-6, maxiterations = 20 (hard-coded), no restarts")
    print(f"mr_flag_rate {mr_flag / count:.4f}")
    print(f"mr_pose_ok_rate {pose_ok / count:.4f}")
    print(f"mr_success_rate {success / count:.4f}  (flag, pose within 1e-6, within limits after 2π wraps)")
    print(f"mr_nan_results {nan}")
    print(f"mr_mean_us {mean:.1f}")
    print(f"mr_p50_us {p50:.1f}")
    print(f"mr_p99_us {p99:.1f}")
    if args.restarts > 0:
        mean_r, p50_r, p99_r = stats(times_r)
        print(f"mr+{args.restarts}_restarts_success_rate {success_r / count:.4f}")
        print(f"mr+{args.restarts}_restarts_mean_attempts {attempts_r / count:.3f}")
        print(f"mr+{args.restarts}_restarts_mean_us {mean_r:.1f}")
        print(f"mr+{args.restarts}_restarts_p99_us {p99_r:.1f}")
    if "poe_success_rate" in d:
        print(f"poe_success_rate {d['poe_success_rate']:.4f}  (from ik_sweep, same targets)")
        print(f"poe_mean_us {d['poe_mean_us']:.2f}")
        print(f"speedup_mean {mean / d['poe_mean_us']:.0f}x")


if __name__ == "__main__":
    main()
