"""The hull-cache fixture of the mesh tests, and the zoo's summary table (entry, DoF, worst
relative error per quantity, status) printed after the run; test_zoo.py fills
zoo_oracle.RESULTS."""

import pytest
import zoo_oracle as zo

QUANTITIES = ("fk", "J_s", "J_b", "rnea", "crba", "aba")


@pytest.fixture(scope="module")
def hull_cache(tmp_path_factory):
    """poe's mesh-hull cache in a temporary directory for a test module (POE_CACHE_DIR), so the
    meshes are read, not taken from an earlier run's cache."""
    mp = pytest.MonkeyPatch()
    mp.setenv("POE_CACHE_DIR", str(tmp_path_factory.mktemp("poe-cache")))
    yield
    mp.undo()


def pytest_terminal_summary(terminalreporter):
    rows = zo.RESULTS
    if not rows:
        return
    tr = terminalreporter
    tr.section("zoo: poe vs Pinocchio, max relative error (tolerance 1e-9)")
    head = f"{'entry':38} {'dof':>3} " + " ".join(f"{q:>8}" for q in QUANTITIES) + "  status"
    tr.write_line(head)
    for r in rows:
        errs = " ".join(f"{r[q]:8.1e}" if q in r else f"{'-':>8}" for q in QUANTITIES)
        tr.write_line(f"{r['name']:38} {r['dof']:>3} {errs}  {r['status']}")
    ok = sum(1 for r in rows if r["status"] == "ok")
    tr.write_line(f"{ok} of {len(rows)} chains agree")
