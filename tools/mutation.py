"""Mutation harness: plausible bugs applied to a copy of the repository must each make its tests fail.

Each :data:`MUTATIONS` entry names a bug an outside audit found (or could) pass every test: one exact source
snippet of a committed file replaced by a wrong one. For each mutation the harness

1. runs the mutation's tests on the unmutated copy (the baseline: they must pass, else nothing can be judged),
2. applies the mutation to the copy and runs the same tests: a failing test run **kills** it; a passing one means
   it **survived** (the tests cannot tell the bug from the code),
3. restores the file.

The copy is a temporary ``git worktree`` of a commit (default ``HEAD``: committed code only, not the working
tree's edits) in the system temp folder, removed afterwards. Its packages are imported from the copy (its roots
first on ``PYTHONPATH``, checked before anything runs), with the current interpreter and its installed
dependencies. Exit status 0 when every selected mutation is killed, 1 when one survives, does not apply (its
snippet is no longer in the file: update the table) or its baseline fails.

    python tools/mutation.py                      # every mutation
    python tools/mutation.py --list               # names, files, tests
    python tools/mutation.py --only set_state_noop,success_always_true --json
"""

from __future__ import annotations

import argparse
import json
import os
import re
import shutil
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]


@dataclass(frozen=True)
class Mutation:
    """One plausible bug: ``old`` (exactly once in ``path``) becomes ``new``; ``tests`` are pytest arguments."""

    name: str
    path: str
    old: str
    new: str
    tests: tuple[str, ...]
    why: str


EXPORT_TESTS = tuple(
    f"plugins/rwsdk-export/tests/{f}"
    for f in ("test_export_formats.py", "test_export_readback.py", "test_lerobot_columns.py", "test_export_kinds.py")
)
"""The exporter tests that read every format back with its own reader (not the Ray, pipeline or LeRobot-env ones)."""

MUTATIONS: tuple[Mutation, ...] = (
    Mutation(
        "lerobot_action_is_state",
        "plugins/rwsdk-export/rwsdk_export/lerobot_columns.py",
        '"action": a["action"],',
        '"action": np.concatenate([q, np.zeros((len(q), 1))], axis=1),',
        EXPORT_TESTS,
        "LeRobot action written as the current q with the gripper 0 (issue 23)",
    ),
    Mutation(
        "hdf5_actions_reversed",
        "plugins/rwsdk-export/rwsdk_export/hdf5.py",
        'g.create_dataset("actions", data=a["action"], **kw)',
        'g.create_dataset("actions", data=a["action"][::-1], **kw)',
        EXPORT_TESTS,
        "HDF5 actions reversed in time (issue 23)",
    ),
    Mutation(
        "ee_quat_xyzw",
        "plugins/rwsdk-export/rwsdk_export/episode.py",
        'out["ee_pos"], out["ee_quat"] = _pos_quat(tr.ee_poses, n)',
        'out["ee_pos"], out["ee_quat"] = _pos_quat(tr.ee_poses, n)\n    out["ee_quat"] = np.roll(out["ee_quat"], -1, axis=1)',
        EXPORT_TESTS,
        "TCP quaternion written x, y, z, w instead of w, x, y, z in every format (issue 23)",
    ),
    Mutation(
        "set_state_noop",
        "plugins/rwsdk-mujoco/rwsdk_mujoco/simulator.py",
        "mujoco.mj_setState(m, d, np.asarray(state, float), spec)",
        "np.asarray(state, float)  # mutation: the state is never set",
        (
            "conformance_tests/test_conformance_first_party.py::test_first_party_plugin_conforms[mujoco:simulator.state_restore]",
            "plugins/rwsdk-mujoco/tests/test_mujoco_replay.py::test_physics_replay_is_deterministic_and_state_restores",
        ),
        "MujocoSimulator.set_state does nothing (issue 23)",
    ),
    Mutation(
        "gripper_frame_sign",
        "plugins/rwsdk-grasp/rwsdk_grasp/frames.py",
        "z = _handedness(side) * normalize(np.cross(i - w, r - w))",
        "z = -_handedness(side) * normalize(np.cross(i - w, r - w))",
        ("plugins/rwsdk-grasp/tests/test_grasp_frames.py",),
        "whole-hand gripper frame with the palm normal's sign flipped (approach from the back of the hand)",
    ),
    Mutation(
        "success_always_true",
        "plugins/rwsdk-mujoco/rwsdk_mujoco/simulator.py",
        "success=fail is None,",
        "success=True,",
        ("plugins/rwsdk-mujoco/tests/test_mujoco_replay.py::test_gripper_left_open_is_a_failure_with_the_frame_and_reason",),
        "every replay reports success",
    ),
)

CI_SUBSET = ("set_state_noop", "gripper_frame_sign")
"""The mutations tests/test_mutation_harness.py runs (baseline and mutant about 2 minutes together on 2 shared cores)."""


def package_roots(tree: Path) -> list[str]:
    """The copy's import roots: the repository root (rwsdk) and every first-party distribution's project folder."""
    return [
        str(tree),
        *(str(p.parent) for p in sorted([*tree.glob("plugins/*/pyproject.toml"), *tree.glob("embodiments/*/pyproject.toml")])),
    ]


def environment(tree: Path) -> dict[str, str]:
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join([*package_roots(tree), *filter(None, [env.get("PYTHONPATH")])])
    env["PYTHONDONTWRITEBYTECODE"] = "1"
    return env


def check_imports(tree: Path, mutations: tuple[Mutation, ...]) -> None:
    """Every module the mutations touch is imported from the copy, not from the installed tree.

    Raises:
        RuntimeError: a module resolves elsewhere (then a mutation would not be exercised).
    """
    mods = sorted({module_of(m.path) for m in mutations})
    code = "import importlib, sys\nfor m in sys.argv[1:]:\n    print(importlib.import_module(m).__file__)"
    out = subprocess.run([sys.executable, "-c", code, *mods], cwd=tree, env=environment(tree), capture_output=True,
                         text=True, timeout=300)  # fmt: skip
    if out.returncode != 0:
        raise RuntimeError(f"importing {mods} from the copy failed:\n{out.stderr[-2000:]}")
    files = out.stdout.split()
    wrong = [f for f in files if not Path(f).resolve().is_relative_to(tree.resolve())]
    if wrong:
        raise RuntimeError(f"modules imported from outside the copy {tree}: {wrong}")


def module_of(path: str) -> str:
    """Dotted module name of a source path relative to its import root (``plugins/x/pkg/mod.py`` -> ``pkg.mod``)."""
    parts = Path(path).with_suffix("").parts
    if parts[0] in ("plugins", "embodiments"):
        parts = parts[2:]
    return ".".join(parts)


def run_tests(tree: Path, tests: tuple[str, ...], timeout: float) -> tuple[int, str]:
    cmd = [sys.executable, "-m", "pytest", "-x", "-q", "-p", "no:cacheprovider", "--no-header", *tests]
    try:
        p = subprocess.run(cmd, cwd=tree, env=environment(tree), capture_output=True, text=True, timeout=timeout)
    except subprocess.TimeoutExpired:
        return -1, f"timed out after {timeout:.0f} s"
    lines = [ln for ln in p.stdout.strip().splitlines() if ln.strip()]
    return p.returncode, lines[-1] if lines else p.stderr.strip()[-300:]


def apply(tree: Path, m: Mutation) -> str | None:
    """Apply ``m`` in the copy; the original text, or None when its snippet is not exactly once in the file."""
    f = tree / m.path
    if not f.is_file():
        return None
    text = f.read_text()
    if text.count(m.old) != 1:
        return None
    f.write_text(text.replace(m.old, m.new))
    return text


def run(mutations: tuple[Mutation, ...], rev: str, timeout: float, baseline: bool) -> list[dict]:
    """Run ``mutations`` on a worktree of ``rev``; one result per mutation (``status``: killed / survived /
    not applied / baseline fails / timed out)."""
    tmp = Path(tempfile.mkdtemp(prefix="rwsdk-mutation-"))
    tree = tmp / "tree"
    subprocess.run(["git", "-C", str(REPO), "worktree", "add", "--detach", "--quiet", str(tree), rev], check=True)
    results = []
    try:
        check_imports(tree, mutations)
        passed: dict[tuple[str, ...], tuple[int, str]] = {}
        for m in mutations:
            t0 = time.perf_counter()
            res = {"mutation": m.name, "file": m.path, "why": m.why, "tests": list(m.tests)}
            if baseline:
                if m.tests not in passed:
                    passed[m.tests] = run_tests(tree, m.tests, timeout)
                code, last = passed[m.tests]
                if code != 0:
                    results.append({**res, "status": "baseline fails", "detail": last, "seconds": time.perf_counter() - t0})
                    continue
            original = apply(tree, m)
            if original is None:
                results.append({**res, "status": "not applied", "detail": "snippet not exactly once in the file",
                                "seconds": time.perf_counter() - t0})  # fmt: skip
                continue
            try:
                code, last = run_tests(tree, m.tests, timeout)
            finally:
                (tree / m.path).write_text(original)
            status = {0: "survived", 1: "killed", -1: "timed out"}.get(code, f"error (pytest exit {code})")
            if status == "killed" and not re.search(r"\d+ (failed|error)", last):
                status = f"error (pytest exit 1 without a failed test: {last[:80]})"
            results.append({**res, "status": status, "detail": last, "seconds": time.perf_counter() - t0})
    finally:
        subprocess.run(["git", "-C", str(REPO), "worktree", "remove", "--force", str(tree)], check=False)
        shutil.rmtree(tmp, ignore_errors=True)
    return results


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--only", help="comma-separated mutation names (default: all)")
    p.add_argument("--list", action="store_true", help="list the mutations and exit")
    p.add_argument("--rev", default="HEAD", help="commit to copy (default HEAD)")
    p.add_argument("--timeout", type=float, default=900.0, help="seconds per test run (default 900)")
    p.add_argument("--no-baseline", action="store_true", help="skip the unmutated runs")
    p.add_argument("--json", action="store_true", help="print the results as JSON")
    a = p.parse_args(argv)
    by_name = {m.name: m for m in MUTATIONS}
    if a.list:
        for m in MUTATIONS:
            print(f"{m.name}: {m.path}\n    {m.why}\n    tests: {' '.join(m.tests)}")
        return 0
    names = a.only.split(",") if a.only else list(by_name)
    unknown = [n for n in names if n not in by_name]
    if unknown:
        p.error(f"unknown mutations {unknown} (known: {', '.join(by_name)})")
    results = run(tuple(by_name[n] for n in names), a.rev, a.timeout, not a.no_baseline)
    if a.json:
        print(json.dumps(results, indent=2))
    else:
        for r in results:
            print(f"{r['mutation']:<26} {r['status'].upper():<16} {r['seconds']:6.1f} s  {r['detail']}")
    return 0 if all(r["status"] == "killed" for r in results) else 1


if __name__ == "__main__":
    sys.exit(main())
