"""A seeded corpus of hostile inputs (issue 22): >= 10 000 cases per run, in process, with a tally.

Families: the native format (demo and trajectory files: cuts, byte flips, hostile headers and members), the
readers (MediaPipe .npy / .npz, BVH, TUM text, a HOT3D recording), robot descriptions (``rwsdk new embodiment``
on generated URDFs, xacro expressions) and the CLI arguments of ``rwsdk retarget / replay / render / run``.
Each case ends as one of:

- ``clean``: a typed rwsdk error (or the CLI's exit 1 / 2 with its one-line message);
- ``accepted``: it loaded / ran; for byte flips of a native file the result must equal the saved data;
- ``internal``: any other exception (or CLI exit 3), or an accepted byte flip that changed the data;
- ``hang``: it ran past :data:`CASE_SECONDS` (SIGALRM).

``python tests/fuzz_corpus.py [--cases N] [--seed S]`` prints the tally and exits 1 on an internal error or a
hang; ``tests/test_fuzz_corpus.py`` runs it in CI.
"""

from __future__ import annotations

import argparse
import contextlib
import io
import json
import os
import shutil
import signal
import sys
import tempfile
import time
import warnings
import zipfile
from collections import Counter
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np

DATA = Path(__file__).resolve().parent / "data"
CASE_SECONDS = 20.0
"""A case running longer than this is a hang."""


class Hang(BaseException):
    """Raised by SIGALRM inside a case that ran past :data:`CASE_SECONDS`."""


class WrongAccept(Exception):
    """A case loaded but returned data that differs from what was saved."""


@dataclass
class Tally:
    counts: Counter = field(default_factory=Counter)
    seconds: Counter = field(default_factory=Counter)
    by_family: dict[str, Counter] = field(default_factory=dict)
    failures: list[str] = field(default_factory=list)

    def add(self, family: str, seed: int, outcome: str, detail: str = "") -> None:
        self.counts[outcome] += 1
        self.by_family.setdefault(family, Counter())[outcome] += 1
        if outcome in ("internal", "hang") and len(self.failures) < 50:
            self.failures.append(f"{family} seed={seed}: {outcome}: {detail[:300]}")

    def table(self) -> str:
        cols = ("clean", "accepted", "internal", "hang")
        lines = [f"{'family':<18}" + "".join(f"{c:>10}" for c in cols) + f"{'seconds':>10}"]
        for fam, c in sorted(self.by_family.items()):
            lines.append(f"{fam:<18}" + "".join(f"{c[k]:>10}" for k in cols) + f"{self.seconds[fam]:>10.1f}")
        lines.append(f"{'total':<18}" + "".join(f"{self.counts[k]:>10}" for k in cols) + f"{sum(self.seconds.values()):>10.1f}")
        return "\n".join(lines)


# --- byte / text mutations -----------------------------------------------------------------------


def mutate_bytes(rng: np.random.Generator, data: bytes) -> tuple[str, bytes]:
    op = rng.integers(4)
    b = bytearray(data)
    if op == 0:
        return "cut", bytes(b[: int(rng.integers(0, len(b)))])
    if op == 1:
        for _ in range(int(rng.integers(1, 9))):
            b[int(rng.integers(len(b)))] = int(rng.integers(256))
        return "flip", bytes(b)
    if op == 2:
        at = int(rng.integers(len(b)))
        return "insert", bytes(b[:at]) + rng.bytes(int(rng.integers(1, 64))) + bytes(b[at:])
    return "junk", rng.bytes(int(rng.integers(0, 2048)))


NUMBERS = ["nan", "inf", "-inf", "1e308", "1e400", "-1e300", "0", "-0", "1e-320", "", "x", "0x10", "1_0", "9" * 400]


def mutate_text(rng: np.random.Generator, text: str) -> str:
    lines = text.splitlines()
    for _ in range(int(rng.integers(1, 4))):
        if not lines:
            break
        i = int(rng.integers(len(lines)))
        op = rng.integers(6)
        if op == 0:
            del lines[i]
        elif op == 1:
            lines.insert(i, lines[i])
        elif op == 2:
            words = lines[i].split()
            if words:
                words[int(rng.integers(len(words)))] = str(rng.choice(NUMBERS))
                lines[i] = " ".join(words)
        elif op == 3:
            lines[i] = lines[i][: int(rng.integers(len(lines[i]) + 1))]
        elif op == 4:
            lines[i] = lines[i].replace(",", ",,", 1) if "," in lines[i] else lines[i] + " 1"
        else:
            lines = lines[: i + 1]
    return "\n".join(lines) + ("\n" if rng.random() < 0.8 else "")


def hostile_json(rng: np.random.Generator, depth: int = 0) -> Any:
    k = rng.integers(9 if depth < 4 else 5)
    if k == 0:
        return None
    if k == 1:
        return bool(rng.integers(2))
    if k == 2:
        return int(rng.choice([0, -1, 1, 2**63, -(2**63) - 1, 10**30]))
    if k == 3:
        return float(rng.choice([0.5, -1e300, 1e308, 1e-300]))
    if k == 4:
        return str(rng.choice(["", "x", "../../etc/passwd", "canonical", "world", "\x00", "right", "a" * 300]))
    if k in (5, 6):
        return [hostile_json(rng, depth + 1) for _ in range(int(rng.integers(0, 4)))]
    return {str(rng.choice(["name", "side", "frame", "shape", "x", ""])): hostile_json(rng, depth + 1) for _ in range(3)}


def huge_npy(shape: tuple[int, ...], dtype: str = "<f8") -> bytes:
    b = io.BytesIO()
    np.lib.format.write_array_header_1_0(b, {"descr": dtype, "fortran_order": False, "shape": shape})
    return b.getvalue() + b"\0" * 256


# --- the families --------------------------------------------------------------------------------


class Corpus:
    def __init__(self, work: Path):
        import rwsdk
        from rwsdk.core.trajectory import RobotTrajectory
        from rwsdk.io.native import save

        self.work = work
        self.demo = rwsdk.generate_pick_and_place(0, duration=1.0)
        self.demo_bytes = save(self.demo, work / "demo0.npz").read_bytes()
        names = tuple(f"j{i}" for i in range(7))
        n = 12
        self.traj = RobotTrajectory("panda", names, np.arange(n) / 30.0, np.linspace(0, 1, n * 7).reshape(n, 7),
                                    gripper=np.linspace(0, 1, n))  # fmt: skip
        self.traj_bytes = save(self.traj, work / "traj0.npz").read_bytes()
        with zipfile.ZipFile(io.BytesIO(self.demo_bytes)) as z:
            self.members = {n: z.read(n) for n in z.namelist()}
        self.bvh_text = self._small_bvh()
        self.tum_text = "\n".join(f"{t / 30:.6f} {0.1 * t:.3f} 0.2 0.3 0 0 0 1" for t in range(20)) + "\n"
        self.hot3d = work / "hot3d"
        shutil.copytree(DATA / "hot3d", self.hot3d)
        self.hot3d_files = {
            p.name: p.read_text() for p in (self.hot3d / "P0003_c701bd11").iterdir() if p.suffix in (".csv", ".json", ".jsonl")
        }
        self.urdf_dir = work / "urdfpkg" / "urdf"
        self.urdf_dir.mkdir(parents=True)
        (self.urdf_dir.parent / "meshes").mkdir()
        (self.urdf_dir.parent / "meshes" / "m.stl").write_text("solid s\nendsolid s\n")
        os.mkfifo(work / "fifo")

    @staticmethod
    def _small_bvh() -> str:
        lines = [
            "HIERARCHY",
            "ROOT hips",
            "{",
            "OFFSET 0 0 0",
            "CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation",
        ]
        lines += ["JOINT chest", "{", "OFFSET 0 80 0", "CHANNELS 3 Zrotation Xrotation Yrotation"]
        lines += ["End Site", "{", "OFFSET 0 80 0", "}", "}", "}", "MOTION", "Frames: 5", "Frame Time: 0.033333"]
        lines += [" ".join(str(v) for v in [0, 90 + i, 0, i, 0, 0, 0, i, 0]) for i in range(5)]
        return "\n".join(lines) + "\n"

    # each family: (rng, path) -> (runner, check) where runner() does the work and check(result) validates an accept

    def native_demo(self, rng: np.random.Generator) -> Callable[[], Any]:
        import rwsdk

        path = self.work / "case_demo.npz"
        k = rng.integers(3)
        if k == 0:
            how, data = mutate_bytes(rng, self.demo_bytes)
        else:
            members = dict(self.members)
            name = str(rng.choice(sorted(members)))
            if k == 1:
                members[name] = huge_npy(tuple(int(x) for x in rng.choice([0, 1, 3, 10**6, 10**12], size=rng.integers(0, 4))),
                                         str(rng.choice(["<f8", "|b1", "<i8", "|O", "<U5", "|V8"])))  # fmt: skip
            else:
                raw = json.dumps(hostile_json(rng)).encode() if name != "__rwsdk__.npy" else self._header_edit(rng)
                buf = io.BytesIO()
                np.save(buf, np.frombuffer(raw, dtype=np.uint8))
                members[name] = buf.getvalue()
            out = io.BytesIO()
            with zipfile.ZipFile(out, "w") as z:
                for n, v in members.items():
                    z.writestr(n, v)
            how, data = "member", out.getvalue()
        path.write_bytes(data)

        def run() -> None:
            got = rwsdk.load(path)
            if how == "flip" and not _same_arrays(got, self.demo):
                raise WrongAccept("a byte flip changed the loaded data")

        return run

    def _header_edit(self, rng: np.random.Generator) -> bytes:
        header = json.loads(np.load(io.BytesIO(self.members["__rwsdk__.npy"])).tobytes().decode())
        key = str(rng.choice(sorted(header)))
        if rng.random() < 0.2:
            header = {"schema": header["schema"], "schema_version": header["schema_version"], key: "[" * 5000}
            return json.dumps(header).encode().replace(b'"' + b"[" * 5000 + b'"', b"[" * 5000 + b"]" * 5000)
        header[key] = hostile_json(rng)
        return json.dumps(header).encode()

    def native_trajectory(self, rng: np.random.Generator) -> Callable[[], Any]:
        from rwsdk.io.native import load_trajectory

        path = self.work / "case_traj.npz"
        how, data = mutate_bytes(rng, self.traj_bytes)
        path.write_bytes(data)

        def run() -> None:
            got = load_trajectory(path)
            if how == "flip" and not (
                np.array_equal(got.q, self.traj.q) and np.array_equal(got.timestamps, self.traj.timestamps)
            ):
                raise WrongAccept("a byte flip changed the loaded trajectory")

        return run

    def mediapipe(self, rng: np.random.Generator) -> Callable[[], Any]:
        import rwsdk

        k = rng.integers(4)
        T = int(rng.choice([0, 1, 2, 5, 30]))
        shape = [T, 21, 3] if rng.random() < 0.7 else [T, int(rng.integers(0, 30)), int(rng.integers(0, 5))]
        kp = rng.normal(size=shape) * float(rng.choice([0.05, 1e300, 0]))
        if kp.size and rng.random() < 0.3:
            kp.flat[int(rng.integers(kp.size))] = float(rng.choice([np.nan, np.inf]))
        dtype = str(rng.choice(["f8", "f4", "i4", "u1", "c16", "U3", "b1"]))
        arr = kp.astype(dtype) if dtype not in ("U3",) else kp.astype(str).astype("U3")
        if k == 0:
            path = self.work / "case_mp.npy"
            np.save(path, arr)
        elif k == 1:
            path = self.work / "case_mp.npz"
            extra: dict[str, Any] = {}
            if rng.random() < 0.7:
                ts = (
                    np.cumsum(rng.choice([1 / 30, 0, -1, 1e300, np.nan], size=max(T, 1)))
                    if rng.random() < 0.5
                    else np.arange(T) / 30
                )
                extra["timestamps"] = ts
            if rng.random() < 0.4:
                extra["side"] = np.array(str(rng.choice(["left", "right", "up", ""])))
            if rng.random() < 0.4:
                extra["valid"] = rng.random(size=max(T, 1)) < 0.5
            np.savez(path, keypoints=arr, **extra)
        elif k == 2:
            path = self.work / "case_mp_huge.npz"
            with zipfile.ZipFile(path, "w") as z:
                z.writestr("keypoints.npy", huge_npy((int(rng.choice([10**6, 10**9, 10**12])), 21, 3)))
        else:
            path = self.work / "case_mp_bytes.npz"
            buf = io.BytesIO()
            np.savez_compressed(buf, keypoints=np.zeros((5, 21, 3)))
            path.write_bytes(mutate_bytes(rng, buf.getvalue())[1])
        return lambda: rwsdk.load_demo(path, reader="mediapipe")

    def bvh(self, rng: np.random.Generator) -> Callable[[], Any]:
        import rwsdk

        path = self.work / "case.bvh"
        text = mutate_text(rng, self.bvh_text)
        if rng.random() < 0.05:
            depth = int(rng.choice([100, 300, 2000]))
            head = ["HIERARCHY", "ROOT r", "{", "OFFSET 0 0 0", "CHANNELS 3 Xposition Yposition Zposition"]
            head += [ln for i in range(depth) for ln in (f"JOINT j{i}", "{", "OFFSET 0 0 1", "CHANNELS 0")]
            text = "\n".join([*head, *["}"] * (depth + 1), "MOTION", "Frames: 1", "Frame Time: 0.1", "0 0 0"]) + "\n"
        path.write_text(text)
        return lambda: rwsdk.load_demo(path, reader="bvh")

    def tum(self, rng: np.random.Generator) -> Callable[[], Any]:
        import rwsdk

        path = self.work / "case_tum.txt"
        path.write_text(mutate_text(rng, self.tum_text))
        return lambda: rwsdk.load_demo(path, reader="tum_trajectory")

    def hot3d_case(self, rng: np.random.Generator) -> Callable[[], Any]:
        import rwsdk

        rec = self.hot3d / "P0003_c701bd11"
        name = str(rng.choice(sorted(self.hot3d_files)))
        for n, text in self.hot3d_files.items():  # restore the previous case's edit
            if (rec / n).is_symlink() or (rec / n).read_text() != text:
                (rec / n).unlink()
                (rec / n).write_text(text)
        if rng.random() < 0.05:
            (rec / name).unlink()
            (rec / name).symlink_to("/dev/zero" if rng.random() < 0.5 else str(self.work / "fifo"))
        else:
            (rec / name).write_text(mutate_text(rng, self.hot3d_files[name]))
        return lambda: rwsdk.load_demo(rec, reader="hot3d")

    def urdf(self, rng: np.random.Generator) -> Callable[[], Any]:
        from rwsdk.templates import new_embodiment

        names = ["j", 'q"x', "a\nb", "c]", "", "${x}", "日本", "l" * 200]
        limits = ["-1", "1", "nan", "inf", "1e308", "x", ""]
        good_uri = "package://urdfpkg/meshes/m.stl"
        uris = ["package://urdfpkg/meshes/m.stl", "package://etc/hostname", "package://urdfpkg/../x.stl", "/etc/passwd",
                "file:///etc/passwd", "../meshes/m.stl", "package://proc/self/environ", "m.stl", ""]  # fmt: skip

        def link(i: int) -> str:
            uri = good_uri if rng.random() < 0.8 else str(rng.choice(uris))
            geom = f'<visual><geometry><mesh filename="{_x(uri)}"/></geometry></visual>' if rng.random() < 0.5 else ""
            return f'<link name="l{i}">{geom}</link>'

        n = int(rng.integers(1, 4))
        links = [link(i) for i in range(n + 1)]
        joints = []
        for i in range(n):
            jt = str(rng.choice(["revolute", "prismatic", "continuous", "fixed", "bogus"], p=[0.6, 0.1, 0.1, 0.1, 0.1]))
            lo, hi = ("-1", "1") if rng.random() < 0.8 else (str(rng.choice(limits)) for _ in range(2))
            jn = (_x(str(rng.choice(names))) if rng.random() < 0.5 else "j") + str(i)
            parent = f"l{i}" if rng.random() < 0.9 else f"l{int(rng.integers(n + 1))}"
            joints.append(f'<joint name="{jn}" type="{jt}"><parent link="{parent}"/><child link="l{i + 1}"/>'
                          f'<axis xyz="0 0 1"/><limit lower="{lo}" upper="{hi}" effort="1" velocity="1"/></joint>')  # fmt: skip
        robot_name = _x(str(rng.choice(["r", 'r"\ndependencies = ["evil"]', "'''", "\\"])))
        text = f'<robot name="{robot_name}">' + "".join(links + joints) + "</robot>"
        if rng.random() < 0.1:
            text = text[: int(rng.integers(len(text)))]
        fname = str(rng.choice(["r.urdf", 'x";__import__("os").system("touch pwned");"y.urdf', "r.xml"], p=[0.6, 0.3, 0.1]))
        path = self.urdf_dir / fname
        for p in self.urdf_dir.iterdir():
            p.unlink()
        path.write_text(text)
        out = self.work / "urdf_out"
        shutil.rmtree(out, ignore_errors=True)
        kind = str(rng.choice(["arm", "hand", "humanoid"], p=[0.8, 0.1, 0.1]))

        def run() -> None:
            dest = new_embodiment("fuzzbot", path, out, kind=kind)
            for f in dest.rglob("*"):  # nothing outside the distribution, no payload ran
                if not f.resolve().is_relative_to(dest.resolve()):
                    raise WrongAccept(f"{f} leaves the distribution")
            if (Path.cwd() / "pwned").exists():
                raise WrongAccept("a file name ran code")

        return run

    def xacro_expression(self, rng: np.random.Generator) -> Callable[[], Any]:
        from rwsdk.kinematics.loading import expand_xacro

        atoms = ["1", "2.5", "'_'", "'_'+'_class_'+'_'", "math.pi", "x", "python.vars", "python.type", "str.mro()",
                 "xacro.load_yaml('/etc/hostname')", "(lambda: 1)", "[i for i in [1,2]]", "(g for g in [1])", "len([1])",
                 "(1).real", "''.join", "max(1,2)", "dict(a=1)", "x.gi_frame", "open", "exec", "$(env HOME)",
                 "$(eval 1+1)"]  # fmt: skip
        ops = ["+", "*", ".", "(", ")", "[", "]", ",", " if 1 else ", ":="]
        expr = "".join(
            str(rng.choice(atoms)) if rng.random() < 0.6 else str(rng.choice(ops)) for _ in range(int(rng.integers(1, 6)))
        )
        path = self.urdf_dir / "e.urdf.xacro"
        for p in self.urdf_dir.iterdir():
            p.unlink()
        body = (
            f'<xacro:property name="x" value="3"/><link name="${{{_x(expr)}}}"/>'
            if "$(" not in expr
            else f'<link name="{_x(expr)}"/>'
        )
        path.write_text(f'<robot name="r" xmlns:xacro="http://www.ros.org/wiki/xacro">{body}</robot>')

        def run() -> None:
            expand_xacro(path)
            if (Path.cwd() / "pwned").exists():
                raise WrongAccept("an expression ran code")

        return run

    def cli(self, rng: np.random.Generator) -> Callable[[], Any]:
        from rwsdk.cli.main import main

        garbage = self.work / "garbage.npz"
        if not garbage.exists():
            garbage.write_bytes(b"PK\x03\x04 not a zip")
        badtraj = self.work / "badtraj.npz"
        if not badtraj.exists():
            from rwsdk.io.native import save

            save(replace(self.traj, gripper=np.full(self.traj.num_frames, 5.0)), badtraj)
        paths = [str(garbage), str(self.work / "missing.npz"), str(self.work), str(self.work / "fifo"), "/dev/zero",
                 str(badtraj), str(self.work / "case.bvh"), "", "-", "--", "x" * 300]  # fmt: skip
        nums = ["0", "-1", "1", "1e9", "1e-9", "nan", "inf", "-inf", "x", "", "99999999999999999999"]
        cmd = str(rng.choice(["retarget", "replay", "render", "run"]))
        opts = {
            "retarget": ["--embodiment", "--hand", "--ik-backend", "--out", "--reader", "--json", "--retime"],
            "replay": ["--generate", "--speed", "--seed0", "--mode", "--embodiment", "--reader", "--json", "--hold-rot-tol"],
            "render": ["--out", "--demo", "--width", "--height", "--randomize", "--mode", "--gl", "--json"],
            "run": ["--out", "--workers", "--json"],
        }[cmd]
        argv = [cmd]
        if cmd == "run":
            toml = self.work / "pipe.toml"
            toml.write_text(str(rng.choice(['[input]\npath = "/nonexistent"\n', "[[[", 'x = 1e400\n', "[input]\npath = 3\n",
                                            f'[input]\npath = "{self.work / "fifo"}"\n', ""])))  # fmt: skip
            argv.append(str(toml) if rng.random() < 0.8 else str(rng.choice(paths)))
        elif cmd != "replay" or rng.random() < 0.5:
            argv.append(str(rng.choice(paths)))
        for _ in range(int(rng.integers(0, 4))):
            o = str(rng.choice(opts))
            argv.append(o)
            if o in ("--json", "--retime"):
                continue
            if o == "--generate":  # never a real replay: those take seconds per demo
                argv.append(str(rng.choice(["-1", "0", "x", "1e9", ""])))
            elif o == "--out" and cmd == "render":
                argv.append(str(rng.choice([str(self.work), str(self.work / "o.mp4"), str(self.work / "o.txt"), "/dev/null"])))
            elif o == "--out":
                argv.append(str(rng.choice([str(self.work / "out_dir"), "/dev/null", str(self.work / "fifo")])))
            elif o in ("--embodiment", "--mode", "--reader", "--gl", "--hand", "--ik-backend"):
                argv.append(str(rng.choice(["panda", "bogus", "", "all-arms", "native", "egl", "right", "x" * 100])))
            else:
                argv.append(str(rng.choice(nums)))
        if cmd == "replay" and "--generate" not in argv and len(argv) == 1:
            argv += ["--generate", "0"]
        if cmd == "retarget" and len(argv) > 1 and argv[1] == str(self.work / "case.bvh"):
            argv[1] = str(garbage)  # a valid BVH would run a real retarget (seconds)
        valid = cmd == "retarget" and rng.random() < 0.5
        if valid:  # a real retarget of the 1 s generated demo (~0.1 s warm), hostile options after it
            out_dir = self.work / f"valid_{int(rng.integers(1 << 30))}"
            argv = ["retarget", str(self.work / "demo0.npz"), "-e", "panda", "--out", str(out_dir), *argv[2:]]

        def run() -> None:
            out, err = io.StringIO(), io.StringIO()
            with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
                try:
                    code = main(argv)
                except SystemExit as exc:  # argparse's usage errors
                    code = exc.code if isinstance(exc.code, int) else 2
            if code == 3 or code not in (0, 1, 2):
                raise RuntimeError(f"exit {code}: {argv}: {err.getvalue().strip()[-300:]}")
            if code in (1, 2):
                from rwsdk.errors import RwsdkError

                raise RwsdkError(err.getvalue())
            if valid:  # exit 0 must mean a usable trajectory was written where the last --out points
                outs = [argv[i + 1] for i, a in enumerate(argv[:-1]) if a == "--out"]
                _accepted_retarget(Path(outs[-1]), argv)

        return run


def _accepted_retarget(out: Path, argv: list[str]) -> None:
    """An accepted ``rwsdk retarget``: every embodiment folder under ``out`` holds a trajectory that loads, with
    finite joints inside the arm's limits (WrongAccept otherwise)."""
    from rwsdk.io.native import load
    from rwsdk.retargeting import get_embodiment

    files = sorted(out.glob("*/trajectory.npz"))
    if not files:
        raise WrongAccept(f"exit 0 and no trajectory under {out}: {argv}")
    for f in files:
        traj = load(f)
        lo, hi = get_embodiment(traj.embodiment).joint_limits()
        q = traj.q[:, : len(lo)]  # the arm columns (the gripper's follow its stroke mapping)
        if not (np.isfinite(traj.q).all() and (q >= lo - 1e-9).all() and (q <= hi + 1e-9).all()):
            raise WrongAccept(f"{f}: joints not finite or outside the limits: {argv}")


def _x(s: str) -> str:
    return s.replace("&", "&amp;").replace('"', "&quot;").replace("<", "&lt;").replace("\n", "&#10;")


def _same_arrays(a: Any, b: Any) -> bool:
    try:
        return all(
            np.array_equal(x.keypoints, y.keypoints, equal_nan=True) and np.array_equal(x.timestamps, y.timestamps)
            for x, y in zip(a.hands, b.hands, strict=True)
        ) and all(np.array_equal(x.poses, y.poses, equal_nan=True) for x, y in zip(a.objects, b.objects, strict=True))
    except ValueError:
        return False


WEIGHTS = {
    "native_demo": 2600, "native_trajectory": 2000, "mediapipe": 2000, "bvh": 1500, "tum": 700,
    "hot3d_case": 60, "urdf": 300, "xacro_expression": 500, "cli": 900,
}  # fmt: skip
"""Cases per family at the default 10 560 cases (scaled with ``cases``)."""


def run(cases: int = 10_560, seed: int = 0, work: Path | None = None) -> tuple[Tally, float]:
    """Run ``cases`` seeded cases (families in :data:`WEIGHTS`' proportions); (tally, seconds)."""
    from rwsdk.errors import RwsdkError

    tmp = Path(tempfile.mkdtemp(prefix="rwsdk-fuzz-")) if work is None else work
    cwd = Path.cwd()
    os.chdir(tmp)  # a payload that runs would leave "pwned" here
    tally = Tally()
    total = sum(WEIGHTS.values())
    plan = [f for f, w in WEIGHTS.items() for _ in range(max(1, round(w * cases / total)))]
    t0 = time.perf_counter()

    def alarm(signum: int, frame: Any) -> None:
        raise Hang()

    old = signal.signal(signal.SIGALRM, alarm)
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            corpus = Corpus(tmp)
            for i, family in enumerate(plan):
                rng = np.random.default_rng([seed, i])
                outcome, detail = "accepted", ""
                signal.setitimer(signal.ITIMER_REAL, CASE_SECONDS)
                start = time.perf_counter()
                try:
                    getattr(corpus, family)(rng)()
                except Hang:
                    outcome, detail = "hang", family
                except RwsdkError:
                    outcome = "clean"
                except Exception as exc:
                    outcome, detail = "internal", f"{type(exc).__name__}: {exc}"
                finally:
                    signal.setitimer(signal.ITIMER_REAL, 0)
                tally.seconds[family] += time.perf_counter() - start
                tally.add(family, i, outcome, detail)
    finally:
        signal.signal(signal.SIGALRM, old)
        os.chdir(cwd)
        if work is None:
            shutil.rmtree(tmp, ignore_errors=True)
    return tally, time.perf_counter() - t0


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--cases", type=int, default=10_560)
    p.add_argument("--seed", type=int, default=0)
    a = p.parse_args(argv)
    tally, seconds = run(a.cases, a.seed)
    print(tally.table())
    print(f"{sum(tally.counts.values())} cases in {seconds:.1f} s (seed {a.seed})")
    for f in tally.failures:
        print(f)
    return 1 if tally.counts["internal"] or tally.counts["hang"] else 0


if __name__ == "__main__":
    sys.exit(main())
