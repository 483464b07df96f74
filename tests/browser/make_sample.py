#!/usr/bin/env python3
"""Write a sample `poe view` page without the Rust side.

    python3 tests/browser/make_sample.py OUT.html [--json OUT.json] [--no-clearance]

Builds a realistic POE_DATA (format "poe-view/1"): a 3-joint arm (a yaw joint and two pitch
joints, four link frames with a tool) moving on a quintic profile past two sphere obstacles, a box
and a triangle-list hull; decimated from 401 samples to 201 animation frames, so the header says
"showing 201 of 401 samples". Then it assembles the page from `crates/poe-io/src/view/page.html`
the way `poe view` does: every template line that is exactly a placeholder (surrounding blanks
ignored) is replaced by the file it names, and `{{TITLE}}` by the HTML-escaped title.

Standard library only.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
VIEW = ROOT / "crates" / "poe-io" / "src" / "view"
VENDOR = ROOT / "crates" / "poe-io" / "vendor" / "three"


# --- tiny rigid-body helpers (quaternions are (x, y, z, w)) -------------------------------------


def qmul(a, b):
    ax, ay, az, aw = a
    bx, by, bz, bw = b
    return (
        aw * bx + ax * bw + ay * bz - az * by,
        aw * by - ax * bz + ay * bw + az * bx,
        aw * bz + ax * by - ay * bx + az * bw,
        aw * bw - ax * bx - ay * by - az * bz,
    )


def qaxis(axis, angle):
    s = math.sin(angle / 2)
    return (axis[0] * s, axis[1] * s, axis[2] * s, math.cos(angle / 2))


def qrot(q, v):
    x, y, z, w = q
    p = qmul(qmul(q, (v[0], v[1], v[2], 0.0)), (-x, -y, -z, w))
    return (p[0], p[1], p[2])


def compose(pa, qa, pb, qb):
    """(pa, qa) ∘ (pb, qb)."""
    r = qrot(qa, pb)
    return (pa[0] + r[0], pa[1] + r[1], pa[2] + r[2]), qmul(qa, qb)


def add(a, b):
    return tuple(x + y for x, y in zip(a, b))


def sub(a, b):
    return tuple(x - y for x, y in zip(a, b))


def scale(a, s):
    return tuple(x * s for x in a)


def norm(a):
    return math.sqrt(sum(x * x for x in a))


def rnd(v, nd=6):
    return [round(x, nd) for x in v]


# --- the arm ---------------------------------------------------------------------------------------

H0 = 0.32  # shoulder height
L1 = 0.50  # upper arm
L2 = 0.42  # forearm
LT = 0.10  # tool
Y = (0.0, 0.0, 1.0)
PITCH = (0.0, 1.0, 0.0)
Q_ID = (0.0, 0.0, 0.0, 1.0)
Z_TO_X = qaxis(PITCH, math.pi / 2)  # turns a shape's local z onto the link's x


def fk(q):
    """World poses of the frames link0 (after the yaw joint), link1, link2, tool."""
    p0, r0 = (0.0, 0.0, 0.0), qaxis(Y, q[0])
    p1, r1 = compose(p0, r0, (0.0, 0.0, H0), qaxis(PITCH, -q[1]))
    p2, r2 = compose(p1, r1, (L1, 0.0, 0.0), qaxis(PITCH, -q[2]))
    pt, rt = compose(p2, r2, (L2, 0.0, 0.0), Q_ID)
    return [(p0, r0), (p1, r1), (p2, r2), (pt, rt)]


def capsules(poses):
    """Segments (a, b, radius) approximating the moving links, for the clearance."""
    (_, _), (p1, r1), (p2, r2), (pt, rt) = poses
    tip = add(pt, qrot(rt, (LT, 0.0, 0.0)))
    return [(p1, p2, 0.045), (p2, pt, 0.035), (pt, tip, 0.03)]


def closest_on_segment(a, b, p):
    ab = sub(b, a)
    t = max(0.0, min(1.0, sum(x * y for x, y in zip(sub(p, a), ab)) / max(1e-12, sum(x * x for x in ab))))
    return add(a, scale(ab, t))


OBSTACLES = [
    {"frame": -1, "type": "sphere", "pose": [0.55, -0.38, 0.52, 0, 0, 0, 1], "size": [0.2, 0.2, 0.2],
     "color": [0.9, 0.2, 0.2, 0.4], "name": "sphere_1"},
    {"frame": -1, "type": "sphere", "pose": [0.30, 0.48, 0.78, 0, 0, 0, 1], "size": [0.16, 0.16, 0.16],
     "color": [0.9, 0.2, 0.2, 0.4], "name": "sphere_2"},
    {"frame": -1, "type": "cube", "pose": [0.75, 0.05, 0.10, 0, 0, 0.2588190, 0.9659258],
     "size": [0.3, 0.45, 0.2], "color": [0.9, 0.2, 0.2, 0.4], "name": "bin"},
]


def hull_obstacle():
    """A triangular prism (a wedge) as a flat triangle list, 8 triangles."""
    a = [(-0.1, -0.12, 0.0), (0.1, -0.12, 0.0), (0.0, -0.12, 0.16)]
    b = [(x, -y, z) for x, y, z in a]
    tris = [a[::-1], b, (a[0], a[1], b[1]), (a[0], b[1], b[0]), (a[1], a[2], b[2]), (a[1], b[2], b[1]),
            (a[2], a[0], b[0]), (a[2], b[0], b[2])]
    return [c for tri in tris for v in tri for c in v]


OBSTACLES.append({"frame": -1, "type": "triangles", "pose": [-0.1, -0.62, 0.0, 0, 0, 0.3826834, 0.9238795],
                  "points": [round(c, 6) for c in hull_obstacle()], "color": [0.9, 0.2, 0.2, 0.4], "name": "wedge"})


def obstacle_closest(p):
    """(distance from point p to the nearest obstacle surface, the point on it) for the two spheres
    and the box (the wedge is ignored: it is far away)."""
    best = (math.inf, p)
    for o in OBSTACLES[:2]:
        c, r = tuple(o["pose"][:3]), o["size"][0] / 2
        d = sub(p, c)
        n = norm(d)
        best = min(best, (n - r, add(c, scale(d, r / max(n, 1e-12)))), key=lambda x: x[0])
    box = OBSTACLES[2]
    c, q = tuple(box["pose"][:3]), tuple(box["pose"][3:])
    qi = (-q[0], -q[1], -q[2], q[3])
    loc = qrot(qi, sub(p, c))
    h = [s / 2 for s in box["size"]]
    cl = tuple(max(-hh, min(hh, x)) for x, hh in zip(loc, h))
    d = norm(sub(loc, cl))
    best = min(best, (d, add(c, qrot(q, cl))), key=lambda x: x[0])
    return best


def clearance(poses):
    best = (math.inf, None, None)
    for a, b, r in capsules(poses):
        for k in range(9):
            p = add(a, scale(sub(b, a), k / 8))
            d, on_obs = obstacle_closest(p)
            if d - r < best[0]:
                to_obs = sub(on_obs, p)
                on_arm = add(p, scale(to_obs, r / max(norm(to_obs), 1e-12)))
                if d < 0:
                    on_arm = add(p, scale(to_obs, -r / max(norm(to_obs), 1e-12)))
                best = (d - r, on_arm, on_obs)
    return best


def shapes():
    grey, dark, orange = [0.78, 0.8, 0.83, 1.0], [0.25, 0.27, 0.3, 1.0], [0.93, 0.55, 0.2, 1.0]
    s = [
        {"frame": 0, "type": "cylinder", "pose": [0, 0, 0.16, 0, 0, 0, 1], "size": [0.14, 0.14, 0.26],
         "color": grey, "name": "link0"},
        {"frame": 1, "type": "sphere", "pose": [0, 0, 0, 0, 0, 0, 1], "size": [0.12, 0.12, 0.12],
         "color": dark, "name": "link1"},
        {"frame": 1, "type": "cylinder", "pose": [L1 / 2, 0, 0, *Z_TO_X], "size": [0.09, 0.09, L1],
         "color": orange, "name": "link1"},
        {"frame": 2, "type": "sphere", "pose": [0, 0, 0, 0, 0, 0, 1], "size": [0.1, 0.1, 0.1],
         "color": dark, "name": "link2"},
        {"frame": 2, "type": "cube", "pose": [L2 / 2, 0, 0, 0, 0, 0, 1], "size": [L2, 0.07, 0.07],
         "color": orange, "name": "link2"},
        {"frame": 3, "type": "sphere", "pose": [0, 0, 0, 0, 0, 0, 1], "size": [0.07, 0.07, 0.05],
         "color": dark, "name": "tool"},
    ]
    # a gripper-like pyramid hull pointing along the tool's x
    apex, base = (LT, 0.0, 0.0), [(0.0, 0.035, 0.035), (0.0, -0.035, 0.035), (0.0, -0.035, -0.035), (0.0, 0.035, -0.035)]
    tris = []
    for i in range(4):
        tris += [base[i], base[(i + 1) % 4], apex]
    tris += [base[0], base[2], base[1], base[0], base[3], base[2]]
    s.append({"frame": 3, "type": "triangles", "pose": [0, 0, 0, 0, 0, 0, 1],
              "points": [round(c, 6) for v in tris for c in v], "color": grey, "name": "tool"})
    return [{**x, "pose": rnd(x["pose"], 7)} for x in s]


BASE_SHAPES = [
    {"frame": -1, "type": "cube", "pose": [0, 0, 0.02, 0, 0, 0, 1], "size": [0.34, 0.34, 0.04],
     "color": [0.3, 0.32, 0.36, 1.0], "name": "base"},
    {"frame": -1, "type": "cylinder", "pose": [0, 0, 0.045, 0, 0, 0, 1], "size": [0.2, 0.2, 0.05],
     "color": [0.55, 0.57, 0.6, 1.0], "name": "base"},
]


def quintic(s):
    return 10 * s**3 - 15 * s**4 + 6 * s**5, (30 * s**2 - 60 * s**3 + 30 * s**4)


def sample(with_clearance=True):
    duration, dt = 4.0, 0.01
    n_samples = round(duration / dt) + 1
    qa, qb = (-0.9, 0.35, 0.9), (0.8, 0.95, -0.35)
    frames_every = 2  # 401 samples -> 201 frames (max_frames 300 in this sample)
    t, q, qd, tau, poses, tool, clr, closest = [], [], [], [], [], [], [], []
    desired = []
    for k in range(n_samples):
        tk = k * dt
        s, ds = quintic(tk / duration)
        qk = [a + (b - a) * s for a, b in zip(qa, qb)]
        qdk = [(b - a) * ds / duration for a, b in zip(qa, qb)]
        fr = fk(qk)
        desired.append(rnd(add(fr[3][0], qrot(fr[3][1], (LT, 0, 0))), 5))
        if k % frames_every:
            continue
        # a small tracking error, so the actual tool path differs visibly from the desired one
        err = [0.03 * math.sin(3.0 * tk) * math.sin(math.pi * tk / duration), 0.0, 0.0]
        qk_act = [x + e for x, e in zip(qk, err)]
        fr = fk(qk_act)
        g = 9.81
        tau_k = [
            0.8 * qdk[0] + 1.5 * math.sin(2 * math.pi * tk / duration),
            g * (2.4 * 0.25 * math.cos(qk[1]) + 1.6 * (0.5 * math.cos(qk[1]) + 0.21 * math.cos(qk[1] + qk[2]))),
            g * 1.6 * 0.21 * math.cos(qk[1] + qk[2]) + 0.6 * qdk[2],
        ]
        t.append(round(tk, 6))
        q.append(rnd(qk_act))
        qd.append(rnd(qdk))
        tau.append(rnd(tau_k, 4))
        poses.append([rnd([*p, *r]) for p, r in fr])
        tool.append(rnd(add(fr[3][0], qrot(fr[3][1], (LT, 0, 0))), 5))
        if with_clearance:
            d, a, b = clearance(fr)
            clr.append(round(d, 5))
            closest.append([rnd(a, 5), rnd(b, 5)])
    return {
        "format": "poe-view/1",
        "title": f"poe plan: demo3, method si-poe, {n_samples} samples over {duration:g} s (sample scenario)",
        "robot": "demo3",
        "method": "si-poe",
        "samples": n_samples,
        "max_frames": 300,
        "joint_names": ["shoulder_yaw", "shoulder_pitch", "elbow_pitch"],
        "limits": {"lower": [None, -0.4, -2.4], "upper": [None, 1.6, 2.4],
                   "velocity": [1.5, 1.0, 1.2], "effort": [20.0, 60.0, 8.0]},
        "t": t, "q": q, "qd": qd, "tau": tau,
        "frames": ["link0", "link1", "link2", "tool"],
        "poses": poses,
        "shapes": shapes(),
        "base_shapes": BASE_SHAPES,
        "obstacles": OBSTACLES,
        "desired_path": desired,
        "tool_path": tool,
        "clearance": clr if with_clearance else None,
        "margin_m": 0.05 if with_clearance else None,
        "closest": closest if with_clearance else None,
    }


# --- the page, exactly as `poe view` assembles it -----------------------------------------------

PLACEHOLDERS = {
    "/*POE:STYLE*/": VIEW / "viewer.css",
    "/*POE:THREE*/": VENDOR / "three.min.js",
    "/*POE:ORBIT*/": VENDOR / "OrbitControls.js",
    "/*POE:VIEWER*/": VIEW / "viewer.js",
}


def data_script(data: dict) -> str:
    text = json.dumps(data, separators=(",", ":"), ensure_ascii=False, allow_nan=False)
    return "const POE_DATA = " + text.replace("</", "<\\/") + ";"


def html_escape(s: str) -> str:
    return s.replace("&", "&amp;").replace("<", "&lt;").replace(">", "&gt;").replace('"', "&quot;")


def assemble(data: dict, template: Path = VIEW / "page.html") -> str:
    """The page, line by line like `render_html` in crates/poe-io/src/view/mod.rs: a line that is
    exactly a placeholder (trimmed) becomes the content plus a newline; `{{TITLE}}` elsewhere
    becomes the escaped title."""
    out = []
    seen = set()
    title = html_escape(data.get("title") or "poe plan")
    for line in template.read_text(encoding="utf-8").splitlines(keepends=True):
        key = line.strip()
        if key == "/*POE:DATA*/":
            out.append(data_script(data) + "\n")
            seen.add(key)
        elif key in PLACEHOLDERS:
            out.append(PLACEHOLDERS[key].read_text(encoding="utf-8") + "\n")
            seen.add(key)
        else:
            out.append(line.replace("{{TITLE}}", title))
    missing = {"/*POE:DATA*/", *PLACEHOLDERS} - seen
    if missing:
        raise SystemExit(f"error: {template}: missing placeholder lines {sorted(missing)}")
    return "".join(out)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("out", type=Path, help="the HTML file to write")
    ap.add_argument("--json", type=Path, help="also write POE_DATA as JSON here")
    ap.add_argument("--no-clearance", action="store_true", help="clearance, margin_m and closest null")
    a = ap.parse_args(argv)
    data = sample(with_clearance=not a.no_clearance)
    if a.json:
        a.json.write_text(json.dumps(data), encoding="utf-8")
    a.out.write_text(assemble(data), encoding="utf-8")
    print(f"wrote {a.out} ({a.out.stat().st_size} bytes, {len(data['t'])} frames)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
