"""Load time of a URDF robot with its collision meshes through the wheel (#16): a cold hull
cache, the in-process cache (second load in the same process) and the disk cache (a new process),
plus the CLI (`poe model --json`) cold and warm. Prints hull sizes.

    python benches/mesh_load.py URDF BASE TIP [POE_BIN]

POE_CACHE_DIR is pointed at a fresh temporary directory.
"""

import json
import os
import subprocess
import sys
import tempfile
import time

CHILD = """
import sys, time, json, poe_py
t = time.perf_counter(); r = poe_py.Robot.from_urdf(sys.argv[1], base=sys.argv[2], tip=sys.argv[3]); a = time.perf_counter() - t
t = time.perf_counter(); poe_py.Robot.from_urdf(sys.argv[1], base=sys.argv[2], tip=sys.argv[3]); b = time.perf_counter() - t
print(json.dumps({"first": a, "second": b, "shapes": r.shapes()}))
"""


def main():
    urdf, base, tip = sys.argv[1:4]
    poe = sys.argv[4] if len(sys.argv) > 4 else None
    with tempfile.TemporaryDirectory() as cache:
        env = dict(os.environ, POE_CACHE_DIR=cache)
        run = lambda: json.loads(subprocess.run([sys.executable, "-c", CHILD, urdf, base, tip], env=env,
                                                capture_output=True, text=True, check=True).stdout)  # noqa: E731
        cold, disk = run(), run()
        print(f"wheel: cold cache {cold['first'] * 1e3:.1f} ms, in-process cache {cold['second'] * 1e3:.1f} ms, "
              f"disk cache (new process) {disk['first'] * 1e3:.1f} ms")
        hulls = [s for s in cold["shapes"] if s["kind"] == "convex-hull"]
        print(f"{len(cold['shapes'])} parts, {len(hulls)} hulls, vertices per hull: "
              f"{sorted(s['vertices'] for s in hulls)}, fallbacks: {sum(s['fallback'] for s in cold['shapes'])}")
    if poe:
        with tempfile.TemporaryDirectory() as cache:
            env = dict(os.environ, POE_CACHE_DIR=cache)
            for what in ("cold", "warm"):
                t = time.perf_counter()
                subprocess.run([poe, "model", "--urdf", urdf, "--base", base, "--tip", tip, "--json"], env=env,
                               capture_output=True, check=True)
                print(f"cli ({what} cache, whole process): {(time.perf_counter() - t) * 1e3:.1f} ms")


if __name__ == "__main__":
    main()
