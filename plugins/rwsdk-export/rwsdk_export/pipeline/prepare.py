"""The stages of a unit that depend on its demo alone, computed once per demo and process: read, canonicalize
(with the penetration stage when configured) and each augmenter's output.

A run of D inputs on E embodiments has D x E units, and these stages are the same for every embodiment of one
input (readers and augmenters are deterministic: seeded draws, no clock). Each process keeps the last few results
(:data:`CACHED_DEMOS` inputs), keyed by the input's path and stamp (size and modification time of the file, or of
every file of a folder recording) and the options that shape them, so a worker that runs the next embodiment of the
same demo reuses them. The local pool's parent computes them for the first inputs before it forks its workers
(:func:`prewarm`), together with the imports and the MuJoCo simulator's convex decomposition of every object mesh
(V-HACD, seconds per mesh), so the workers inherit one copy instead of making one each.
"""

from __future__ import annotations

import functools
import json
import os
from pathlib import Path
from typing import Any

CACHED_DEMOS = 4
"""Inputs whose canonical demo and augmentations a process keeps (units are planned input by input)."""


def input_stamp(path: Path) -> tuple[Any, ...]:
    """What identifies the content of an input without reading it: (size, mtime_ns) of a file, or of each file of a
    folder recording with its relative path."""
    path = Path(path)
    if not path.is_dir():
        st = path.stat()
        return (st.st_size, st.st_mtime_ns)
    out = []
    for root, _, files in os.walk(path):
        for name in files:
            p = Path(root) / name
            st = p.stat()
            out.append((str(p.relative_to(path)), st.st_size, st.st_mtime_ns))
    return tuple(sorted(out))


def _demo_key(cfg: dict[str, Any], path: Path) -> tuple[Any, ...]:
    return (str(path), input_stamp(path), cfg.get("reader"), cfg.get("task") or "")


def read_demo(cfg: dict[str, Any], path: Path) -> Any:
    """The input read with ``cfg["reader"]`` (None: sniffed), with ``cfg["task"]`` as its task when the reader gave
    none (``[input] task``: a recording carries no instruction). Cached (module doc)."""
    return _read(_demo_key(cfg, Path(path)))


def canonical_demo(cfg: dict[str, Any], path: Path, resolve: bool | None = None) -> Any:
    """:func:`read_demo` in the canonical frame, through the penetration stage when ``resolve`` (None:
    ``cfg["resolve_penetration"]``): the demo every candidate of a unit starts from. Cached (module doc)."""
    resolve = bool(cfg.get("resolve_penetration", False)) if resolve is None else resolve
    return _canonical(_demo_key(cfg, Path(path)), resolve)


@functools.lru_cache(maxsize=CACHED_DEMOS)
def _read(key: tuple[Any, ...]) -> Any:
    from rwsdk.loading import load_demo

    demo = load_demo(Path(key[0]), reader=key[2])
    return demo.replace(task=key[3]) if key[3] and not demo.task else demo


@functools.lru_cache(maxsize=2 * CACHED_DEMOS)
def _canonical(key: tuple[Any, ...], resolve: bool) -> Any:
    from rwsdk.actions import penetration_stage
    from rwsdk.canonical import canonicalize

    if resolve:  # once per demo; every candidate's trajectory records it (canonical_actions)
        return penetration_stage(_canonical(key, False))
    demo = _read(key)
    return demo if demo.frame == "canonical" else canonicalize(demo)[0]


def augmented(cfg: dict[str, Any], path: Path, name: str, options: dict[str, Any]) -> tuple[Any, ...] | str:
    """The demos augmenter ``name`` makes from :func:`canonical_demo` with ``options``, or the reason it rejected
    the demo (``AugmentationRejected.reason``). Cached (module doc); other errors propagate."""
    resolve = bool(cfg.get("resolve_penetration", False))
    return _augmented(_demo_key(cfg, Path(path)), resolve, name, json.dumps(options, sort_keys=True))


@functools.lru_cache(maxsize=8 * CACHED_DEMOS)
def _augmented(key: tuple[Any, ...], resolve: bool, name: str, options: str) -> tuple[Any, ...] | str:
    from rwsdk_augment import AugmentationRejected

    from rwsdk.plugins.registry import get_plugin

    try:
        return tuple(get_plugin("augmenter", name).augment(_canonical(key, resolve), **json.loads(options)))
    except AugmentationRejected as exc:
        return exc.reason


def applies(augmenter: Any, kind: str | None) -> bool:
    """Whether an augmenter is for embodiments of ``kind`` (its declared ``embodiment_kinds``; none declared: all)."""
    kinds = getattr(type(augmenter), "embodiment_kinds", None)
    return kinds is None or kind in kinds


def prewarm(cfg: dict[str, Any], units: list[tuple[Path, str]], count: int) -> list[str]:
    """Compute the demo stages of the inputs of the first ``count`` units (the ones the workers start with) in this
    process, and the convex decomposition of every object of their candidates (the MuJoCo simulator's, when
    rwsdk-mujoco is installed), so that forked workers inherit them. Anything that fails is left for the unit to
    meet and record. Returns the inputs warmed."""
    from rwsdk.plugins.registry import get_plugin
    from rwsdk.retargeting import get_embodiment

    kinds = set()
    for e in dict.fromkeys(e for _, e in units):
        try:
            kinds.add(get_embodiment(e).info().get("kind"))
        except Exception:  # an embodiment that does not load fails its units, with the reason
            continue
    warmed = []
    for path in dict.fromkeys(p for p, _ in units[:count]):
        try:
            demo = canonical_demo(cfg, path)
        except Exception:
            continue
        candidates = [demo]
        for name, options in cfg["augment"]:
            try:
                if not any(applies(get_plugin("augmenter", name), k) for k in kinds):
                    continue
                out = augmented(cfg, path, name, options)
            except Exception:
                continue
            candidates += [] if isinstance(out, str) else list(out)
        _warm_geometry(candidates)
        warmed.append(str(path))
    return warmed


def _warm_geometry(demos: list[Any]) -> None:
    try:
        from rwsdk_mujoco import object_geometry
    except ImportError:
        return
    import numpy as np

    for d in demos:
        for o in d.objects:
            if o.mesh is not None and np.asarray(o.valid, bool).any():
                try:
                    object_geometry(o)
                except Exception:
                    continue
