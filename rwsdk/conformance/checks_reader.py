"""Reader checks: round trip through the native format, typed errors on malformed input, no invented frames."""

from __future__ import annotations

import shutil
from pathlib import Path
from typing import Any

import numpy as np

from rwsdk.conformance.context import Context
from rwsdk.conformance.registry import CheckFailed, CheckSkipped, check


def _samples(ctx: Context) -> list[Any]:
    if not ctx.declaration.samples:
        raise CheckSkipped("no sample input: the reader declares none (conformance['samples']) and none was given (--sample)")
    missing = [str(s.path) for s in ctx.declaration.samples if not s.path.exists()]
    if missing:
        raise CheckFailed(f"declared sample inputs do not exist: {missing}")
    return list(ctx.declaration.samples)


@check("reader.native_roundtrip", "reader")
def native_roundtrip(ctx: Context) -> str:
    """Every sample reads, saves with rwsdk.save and loads back field-for-field identical (NaN frames included);
    a sample in the native format reads as rwsdk's own loader reads it (a reader of that format loses nothing)."""
    from rwsdk.conformance.compare import differences
    from rwsdk.io.native import load_demo, save
    from rwsdk.io.native_reader import NativeReader

    frames, native = [], 0
    for i, s in enumerate(_samples(ctx)):
        demo = ctx.plugin.read(s.path)
        if NativeReader().sniff(s.path):  # the format's own loader is the reference for what the file holds
            native += 1
            diff = differences(load_demo(s.path), demo, "HOIDemo", skip=("provenance",))
            if diff:
                raise CheckFailed(f"{s.path.name}: reads differently from rwsdk.load_demo of the same file: " + "; ".join(diff))
        path = save(demo, ctx.tmpdir / f"roundtrip_{i}.npz")
        diff = differences(demo, load_demo(path), "HOIDemo", skip=("provenance",))
        if diff:
            raise CheckFailed(f"{s.path.name}: reloaded demo differs: " + "; ".join(diff))
        frames.append(demo.num_frames)
    also = f"; {native} native sample(s) equal rwsdk.load_demo's read" if native else ""
    return f"{len(frames)} sample(s), {frames} frames, identical after save/load{also}"


def _garble(src: Path, dst: Path, how: str, rng: np.random.Generator) -> None:
    """Write a malformed copy of file ``src`` at ``dst`` (same name, so sniffing still matches)."""
    data = src.read_bytes()
    if how == "empty":
        dst.write_bytes(b"")
    elif how == "truncated":
        dst.write_bytes(data[: max(1, len(data) // 2)])
    elif how == "garbage":
        dst.write_bytes(rng.integers(0, 256, size=max(64, min(len(data), 4096)), dtype=np.uint8).tobytes())


def _variants(s: Any, ctx: Context) -> list[tuple[str, Path, bool]]:
    """(label, path, must_fail): empty and garbage must fail; a truncated text may still read (then it must be valid)."""
    rng = ctx.rng(9)
    out: list[tuple[str, Path, bool]] = [("missing path", ctx.tmpdir / "missing" / s.path.name, True)]
    for how in ("empty", "garbage", "truncated"):
        d = ctx.tmpdir / f"malformed_{how}_{abs(hash(str(s.path))) % 10**8}"
        if s.path.is_dir():
            shutil.copytree(s.path, d / s.path.name)
            files = sorted((p for p in (d / s.path.name).rglob("*") if p.is_file()), key=lambda p: -p.stat().st_size)
            for f in files[:3] if how != "empty" else files:
                _garble(f, f, how, rng)
            out.append((f"{how} files in folder", d / s.path.name, how != "truncated"))
        else:
            d.mkdir(parents=True)
            _garble(s.path, d / s.path.name, how, rng)
            out.append((f"{how} file", d / s.path.name, how != "truncated"))
    return out


@check("reader.malformed_typed_errors", "reader")
def malformed_typed_errors(ctx: Context) -> str:
    """Missing, empty, garbage and truncated copies of each sample raise rwsdk.errors (FileFormatError, ValidationError)."""
    from rwsdk.errors import RwsdkError

    problems, n = [], 0
    for s in _samples(ctx):
        for label, path, must_fail in _variants(s, ctx):
            n += 1
            try:
                ctx.plugin.read(path)
            except RwsdkError:
                continue
            except Exception as exc:
                problems.append(f"{s.path.name} ({label}): {type(exc).__name__}: {exc}")
                continue
            if must_fail:
                problems.append(f"{s.path.name} ({label}): read without an error")
    if problems:
        raise CheckFailed("; ".join(problems), problems=problems)
    return f"{n} malformed inputs, each a typed error (or a valid shorter read when truncated)"


def _valid_counts(demo: Any) -> dict[str, int]:
    out = {f"hand:{h.side}": int(np.count_nonzero(h.valid)) for h in demo.hands}
    out.update({f"object:{o.name}": int(np.count_nonzero(o.valid)) for o in demo.objects})
    if demo.body is not None and getattr(demo.body, "valid", None) is not None:
        out["body"] = int(np.count_nonzero(demo.body.valid))
    return out


@check("reader.no_invented_frames", "reader")
def no_invented_frames(ctx: Context) -> str:
    """Frame counts and valid-frame counts equal what the sample declares: gaps stay invalid, never filled in."""
    stated = [s for s in _samples(ctx) if s.frames is not None or s.valid_frames]
    if not stated:
        raise CheckSkipped("no sample states its frames / valid_frames counts")
    problems = []
    for s in stated:
        demo = ctx.plugin.read(s.path)
        if s.frames is not None and demo.num_frames != s.frames:
            problems.append(f"{s.path.name}: {demo.num_frames} frames, the sample has {s.frames}")
        got = _valid_counts(demo)
        for track, n in s.valid_frames.items():
            if got.get(track) != n:
                problems.append(f"{s.path.name}: {track} has {got.get(track)} valid frames, the sample has {n}")
    if problems:
        raise CheckFailed("; ".join(problems))
    return f"{len(stated)} sample(s) match their stated frame counts"


@check("reader.sniff_foreign", "reader")
def sniff_foreign(ctx: Context) -> str:
    """sniff() returns False, never raising, on foreign input (random bytes, an empty folder, a missing path)."""
    rng = ctx.rng(10)
    junk = ctx.tmpdir / "foreign.bin"
    junk.write_bytes(rng.integers(0, 256, 512, dtype=np.uint8).tobytes())
    empty = ctx.tmpdir / "empty_folder"
    empty.mkdir(exist_ok=True)
    claimed = []
    for p in (junk, empty, ctx.tmpdir / "does_not_exist.csv"):
        try:
            r = ctx.plugin.sniff(p)
        except Exception as exc:
            raise CheckFailed(f"sniff({p.name}) raised {type(exc).__name__}: {exc}") from exc
        if not isinstance(r, (bool, np.bool_)):
            raise CheckFailed(f"sniff({p.name}) returned {type(r).__name__}, expected bool")
        if r:
            claimed.append(p.name)
    if claimed:
        raise CheckFailed(f"sniff() claims foreign input as its format: {claimed} (random bytes, empty folder, missing path)")
    return "3 foreign inputs: False, no exception"
