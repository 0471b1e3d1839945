"""Estimator checks: output schema, determinism (same instance and a fresh one), batch equals single; on the
bundled canonical demo (``demo_input``) or on the plugin's declared recordings (``sample_input``)."""

from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import Any

import numpy as np

from rwsdk.conformance.compare import differences
from rwsdk.conformance.context import Context
from rwsdk.conformance.fixtures import canonical_demo
from rwsdk.conformance.registry import CheckFailed, CheckSkipped, check


def schema_problems(out: Any, frames: int) -> list[str]:
    """Problems of an estimator output for a demo of ``frames`` frames: a dataclass of per-frame (T, ...) arrays,
    closures in [0, 1], poses proper SE(3) where finite."""
    if not (dataclasses.is_dataclass(out) and not isinstance(out, type)):
        return [f"output is a {type(out).__name__}, expected a dataclass of per-frame arrays"]
    p, per_frame = [], 0
    for f in dataclasses.fields(out):
        v = getattr(out, f.name)
        if not isinstance(v, np.ndarray) or v.ndim == 0:
            continue
        if v.shape[0] != frames:
            p.append(f"{f.name}: leading dimension {v.shape[0]}, the demo has {frames} frames")
            continue
        per_frame += 1
        if v.dtype.kind == "f" and np.isinf(v).any():
            p.append(f"{f.name}: holds inf")
        if f.name == "closure" and ((v[np.isfinite(v)] < 0) | (v[np.isfinite(v)] > 1)).any():
            p.append(f"{f.name}: values outside [0, 1]")
        if v.shape[1:] == (4, 4) and v.dtype.kind == "f":
            ok = np.isfinite(v).all(axis=(1, 2))
            R = v[ok, :3, :3]
            if len(R) and (np.abs(R @ np.swapaxes(R, 1, 2) - np.eye(3)).max() > 1e-6 or (np.linalg.det(R) < 0).any()):
                p.append(f"{f.name}: finite poses that are not proper rotations")
    if per_frame == 0:
        p.append("output has no per-frame array")
    return p


def _demo(ctx: Context) -> Any:
    return canonical_demo(ctx.seed)


def _samples(ctx: Context) -> list[Any]:
    """The plugin's declared sample inputs (skips when it cannot run here or declares none)."""
    if ctx.declaration.unavailable:
        raise CheckSkipped(f"the estimator cannot run here: {ctx.declaration.unavailable}")
    samples = list(ctx.declaration.samples)
    missing = [str(s.path) for s in samples if not s.path.exists()]
    if missing:
        raise CheckFailed(f"declared sample inputs do not exist: {missing}")
    if not samples:
        raise CheckSkipped("no sample input: the plugin declares none (not installed with it?); pass --sample PATH")
    return samples


def demo_problems(out: Any, sample: Any) -> list[str]:
    """Problems of an estimator output for a sample input (a recording): an :class:`rwsdk.HOIDemo` with frames
    and at least one track, keypoints finite on the frames marked valid, the sample's declared frame counts."""
    from rwsdk.core.demo import HOIDemo

    if not isinstance(out, HOIDemo):
        return [f"output is a {type(out).__name__}, expected an rwsdk.HOIDemo"]
    p = []
    if out.num_frames == 0:
        p.append("no frames")
    if not (out.hands or out.objects or out.body is not None):
        p.append("no hand, object or body track")
    for h in out.hands:
        kp = np.asarray(h.keypoints)[np.asarray(h.valid, bool)]
        if not np.isfinite(kp).all():
            p.append(f"hand:{h.side}: non-finite keypoints on frames marked valid")
    if sample.frames is not None and out.num_frames != sample.frames:
        p.append(f"{out.num_frames} frames, the sample declares {sample.frames}")
    for track, n in sample.valid_frames.items():
        found = [int(np.sum(h.valid)) for h in out.hands if f"hand:{h.side}" == track]
        if not found or found[0] != n:
            p.append(f"{track}: {found[0] if found else 'no'} valid frames, the sample declares {n}")
    return p


@check("estimator.output_schema", "estimator", requires=("demo_input|sample_input",))
def output_schema(ctx: Context) -> str:
    """estimate(demo) on the bundled canonical demo returns a dataclass of (T, ...) arrays with valid values;
    an estimator of recordings (``sample_input``) returns a valid HOIDemo for its first sample."""
    if "demo_input" not in ctx.declaration.capabilities:
        sample = _samples(ctx)[0]
        out = ctx.plugin.estimate(sample.path)
        problems = demo_problems(out, sample)
        if problems:
            raise CheckFailed("; ".join(problems))
        return f"{sample.path.name}: HOIDemo of {out.num_frames} frames, {len(out.hands)} hand track(s)"
    demo = _demo(ctx)
    out = ctx.plugin.estimate(demo)
    problems = schema_problems(out, demo.num_frames)
    if problems:
        raise CheckFailed("; ".join(problems))
    return f"{type(out).__name__} with per-frame arrays over {demo.num_frames} frames"


@check("estimator.deterministic", "estimator", requires=("demo_input|sample_input",))
def deterministic(ctx: Context) -> str:
    """Two calls on the same instance (another input in between) and a fresh instance give identical output."""
    from rwsdk.conformance.fixtures import world_demo

    if "demo_input" in ctx.declaration.capabilities:
        demo: Any = _demo(ctx)
        other: Any = world_demo(ctx.seed + 1)
    else:
        samples = _samples(ctx)
        demo, other = samples[0].path, (samples[-1].path if len(samples) > 1 else None)
    a = ctx.plugin.estimate(demo)
    try:
        if other is not None:
            ctx.plugin.estimate(other)
    except Exception:  # the estimator may need a canonical demo; the interleaving is only there to catch state
        pass
    b = ctx.plugin.estimate(demo)
    diff = differences(a, b, "output", ignore_timing=True)
    if diff:
        raise CheckFailed("same instance, same input, different output: " + "; ".join(diff))
    if ctx.factory is not None:
        fresh = ctx.factory.load()()
        diff = differences(a, fresh.estimate(demo), "output", ignore_timing=True)
        if diff:
            raise CheckFailed("a fresh instance gives a different output: " + "; ".join(diff))
    return "identical output on repeat and on a fresh instance"


@check("estimator.batch_equals_single", "estimator", requires=("demo_input|sample_input", "batch"))
def batch_equals_single(ctx: Context) -> str:
    """estimate_batch([d0, d1]) equals [estimate(d0), estimate(d1)] (demos, or the plugin's sample inputs)."""
    if "demo_input" in ctx.declaration.capabilities:
        from rwsdk.canonical import canonicalize
        from rwsdk.synthetic import generate_pick_and_place

        inputs: list[Any] = [_demo(ctx), canonicalize(generate_pick_and_place(ctx.seed + 1))[0]]
    else:
        paths = [s.path for s in _samples(ctx)]
        inputs = [paths[0], paths[-1]] if len(paths) > 1 else [paths[0], paths[0]]  # the same input twice: no state kept
    batch = list(ctx.plugin.estimate_batch(inputs))
    if len(batch) != len(inputs):
        raise CheckFailed(f"estimate_batch returned {len(batch)} outputs for {len(inputs)} inputs")
    single: dict[str, Any] = {}  # one estimate per distinct sample input (an estimate can take seconds)
    for i, d in enumerate(inputs):
        key = str(d) if isinstance(d, (str, Path)) else str(i)
        if key not in single:
            single[key] = ctx.plugin.estimate(d)
        diff = differences(single[key], batch[i], f"output[{i}]", ignore_timing=True)
        if diff:
            raise CheckFailed("batch differs from single: " + "; ".join(diff))
    names = ", ".join(Path(p).name for p in inputs) if "demo_input" not in ctx.declaration.capabilities else ""
    kind = f"sample inputs ({names})" if names else "demos"
    return f"{len(inputs)} {kind}, batch = single"
