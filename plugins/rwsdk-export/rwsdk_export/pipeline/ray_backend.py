"""The Ray backend of ``rwsdk run --backend ray [--address ADDR]``: the same units, batched into Ray tasks.

No storage shared with the workers is needed. The driver reads every input (a file, or every file of a folder
recording) and ships it through the object store; a task writes its batch's units into a scratch folder of its
own node, returns each finished unit's files (``unit.json``, the episodes' ``.npz`` files) to the driver and
removes the scratch folder. The driver alone writes ``out/``: a unit lands in ``work/<unit_id>`` (staged and
renamed, as the local pool's units) and only then is it recorded as done in the manifest. So a node that cannot see
the input folder or ``out/`` runs its share like any other; rwsdk with its plugins must be installed on every node.

Node loss: a task whose node or worker died (``NodeDiedError``, ``WorkerCrashedError``, ``ObjectLostError`` of
its result, a worker killed for memory) is re-submitted by the driver, one task per unit of the lost batch (a
unit that crashes its worker then takes no other unit down), up to :data:`ATTEMPTS` attempts in all; Ray places
it on a live node. Ray's own task retry is off (``max_retries=0``) so that the driver sees, and the summary lists,
every re-submitted unit. A unit that fails inside the pipeline (a bad demo) is a ``failed`` record as with the
local pool and is not retried; a task that fails outside it (an error on one node, e.g. rwsdk missing there) fails
its units once, naming the error, without a retry. Every unit ends done or failed exactly once.

Speed: consecutive units (one input on each embodiment, then the next input) are batched into tasks of
``batch`` units (default: about four tasks per CPU, at most 8 units each) and at most two tasks per CPU are in
flight, so a lost node costs at most its running batches. Ray reuses a node's worker processes from task to task,
so each keeps what it imported and loaded (robot models, compiled MuJoCo scenes) warm for its next batch.

``address=None`` always starts a fresh local instance (``ray.init(address="local")``) with ``workers`` CPUs,
whatever ``RAY_ADDRESS`` or another Ray on the machine says; a process that already called ``ray.init`` keeps its
instance.
"""

from __future__ import annotations

import json
import os
import shutil
import socket
import tempfile
from collections import deque
from collections.abc import Callable
from pathlib import Path
from typing import Any

from rwsdk.errors import MissingDependencyError, ValidationError

ATTEMPTS = 3  # submissions of one unit in all, when its node or worker dies each time
NO_CPU_S = 60.0  # a run whose cluster has had no CPU for this long records its remaining units as failed


def read_input(path: Path) -> bytes | dict[str, bytes]:
    """What ships to a worker: the file's bytes, or a folder recording as ``{relative path: bytes}`` (every regular
    file under it; hidden entries included, symlinks followed as the local pool's readers would)."""
    if path.is_dir():
        return {str(p.relative_to(path)): p.read_bytes() for p in sorted(path.rglob("*")) if p.is_file()}
    return path.read_bytes()


def _write_input(dest: Path, data: bytes | dict[str, bytes]) -> None:
    dest.parent.mkdir(parents=True, exist_ok=True)
    if isinstance(data, bytes):
        dest.write_bytes(data)
        return
    dest.mkdir(exist_ok=True)
    for rel, blob in data.items():
        f = dest / rel
        if ".." in Path(rel).parts or Path(rel).is_absolute():
            raise ValidationError("shipped recording", "relative paths inside the folder", rel)
        f.parent.mkdir(parents=True, exist_ok=True)
        f.write_bytes(blob)


def run_batch(shared: dict[str, Any], units: list[tuple[str, str, str, int]], *inputs: Any) -> list[tuple[dict, dict]]:
    """The body of one Ray task: ``units`` = (input path relative to the input folder, embodiment, the input's path
    on the driver, index into ``inputs``); ``inputs`` are what :func:`read_input` gave. Returns per unit its manifest
    record (with ``node``) and, for a finished unit, its files ``{name: bytes}`` (else ``{}``)."""
    from rwsdk_export.pipeline.work import run_unit

    node = _node()
    scratch = Path(tempfile.mkdtemp(prefix="rwsdk_ray_"))
    try:
        src, work = scratch / "in", scratch / "work"
        written: set[int] = set()
        out = []
        for rel, emb, source, k in units:
            path = src / rel
            if k not in written:
                _write_input(path, inputs[k])
                written.add(k)
            rec = run_unit({**shared, "folder": str(src)}, str(path), emb, str(work), source=source)
            rec["node"] = node
            files = {}
            if rec["status"] == "done":
                d = work / rec["unit"]
                files = {p.name: p.read_bytes() for p in sorted(d.iterdir()) if p.is_file()}
                shutil.rmtree(d, ignore_errors=True)
            out.append((rec, files))
        return out
    finally:
        shutil.rmtree(scratch, ignore_errors=True)


def _node() -> str:
    try:
        import ray

        if ray.is_initialized():  # get_runtime_context() alone would start a Ray instance
            return ray.get_runtime_context().get_node_id()[:12]
    except ImportError:
        pass
    return socket.gethostname()  # called outside Ray


def land(work: Path, rec: dict[str, Any], files: dict[str, bytes]) -> bool:
    """Write a finished unit's files under ``work/<unit>`` (staged, then renamed); False when it is there already."""
    uid = rec["unit"]
    final = work / uid
    if (final / "unit.json").is_file():
        return False
    for name in files:
        if Path(name).name != name or name.startswith("."):
            raise ValidationError(f"unit {uid}: returned file", "a plain file name", repr(name))
    if "unit.json" not in files:
        raise ValidationError(f"unit {uid}: returned files", "a unit.json", ", ".join(sorted(files)) or "none")
    work.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{uid}.", dir=work))
    try:
        for name, data in files.items():
            with open(tmp / name, "wb") as f:
                f.write(data)
                f.flush()
                os.fsync(f.fileno())
        json.loads((tmp / "unit.json").read_text())  # a truncated result fails here, before it counts as done
        os.replace(tmp, final)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    return True


def _failed(unit: tuple[Path, str], uid: str, stage: str, exc: BaseException, node: str | None = None) -> dict[str, Any]:
    msg = str(exc).strip().splitlines()
    return {
        "unit": uid,
        "demo": str(unit[0]),
        "embodiment": unit[1],
        "status": "failed",
        "stage": stage,
        "error_type": type(exc).__name__,
        "error": msg[-1] if msg else type(exc).__name__,
        "node": node,
    }


def _init(ray: Any, workers: int, address: str | None, env: dict[str, str]) -> bool:
    if ray.is_initialized():
        return False
    kw: dict[str, Any] = {"address": address} if address else {"address": "local", "num_cpus": workers}
    if env:
        kw["runtime_env"] = {"env_vars": env}
    if address and "://" not in address and address != "auto":  # Ray itself retries an unreachable GCS for minutes
        host, _, port = address.rpartition(":")
        try:
            socket.create_connection((host, int(port)), timeout=10).close()
        except (OSError, ValueError) as exc:
            want = "HOST:PORT of a running Ray head (ray start --head)"
            raise ValidationError("--address", want, f"{address}: {exc}") from None
    try:
        ray.init(include_dashboard=False, log_to_driver=False, configure_logging=False, **kw)
    except (ConnectionError, RuntimeError, ray.exceptions.RayError) as exc:
        if not address:
            raise
        why = (str(exc).strip().splitlines() or [type(exc).__name__])[0]
        raise ValidationError(
            "--address", "a running Ray cluster this driver can join (a token-authenticated head also needs "
            "RAY_AUTH_MODE=token and RAY_AUTH_TOKEN_PATH here)", f"{address}: {type(exc).__name__}: {why}",
        ) from None  # fmt: skip
    return True


def run_ray(
    todo: list[tuple[Path, str]],
    shared: dict[str, Any],
    work: Path,
    finish: Callable[[dict[str, Any]], None],
    workers: int,
    address: str | None = None,
    folder: Path | None = None,
    ids: dict[tuple[Path, str], str] | None = None,
    batch: int | None = None,
) -> dict[str, Any]:
    """Run ``todo`` as Ray tasks, landing each finished unit under ``work`` and calling ``finish(record)`` once per
    unit; returns what the summary reports under ``ray``: ``address``, ``nodes`` (units per node), ``batch``,
    ``tasks``, ``retried`` (units re-submitted after a lost node or worker, with the error) and ``lost``.

    ``workers``: the CPUs of a fresh local instance (``address=None``); ignored when joining ``address``.
    ``folder``: the input folder (``shared["folder"]``); ``ids``: the unit ids (``plan`` order).
    """
    try:
        import ray
        from ray import exceptions as rex
    except ImportError:
        raise MissingDependencyError("ray", "ray", "rwsdk-export") from None
    from rwsdk_export.pipeline.work import unit_id

    if batch is not None and batch < 1:
        raise ValidationError("run_ray.batch", ">= 1", str(batch))
    folder = Path(folder or shared["folder"])
    ids = ids or {u: unit_id(u[0], u[1], folder) for u in todo}
    retryable = (rex.NodeDiedError, rex.WorkerCrashedError, rex.ObjectLostError, rex.LocalRayletDiedError,
                 rex.OutOfMemoryError, rex.RaySystemError, rex.ActorDiedError)  # fmt: skip
    env = {k: os.environ[k] for k in ("MUJOCO_GL", "PYOPENGL_PLATFORM") if shared.get("render") and k in os.environ}
    info: dict[str, Any] = {"address": address or "local", "nodes": {}, "retried": [], "lost": 0, "tasks": 0}
    if not todo:  # every unit finished or failed before: no Ray to start
        return info
    started = _init(ray, workers, address, env)
    try:
        cpus = max(1, int(ray.cluster_resources().get("CPU", workers)))
        size = batch or max(1, min(8, -(-len(todo) // (4 * cpus))))
        info["batch"] = size
        task = ray.remote(num_cpus=1, max_retries=0)(run_batch)
        queue: deque[tuple[list[tuple[Path, str]], int]] = deque((todo[i : i + size], 1) for i in range(0, len(todo), size))
        left = {}  # input -> units not yet ended; its shipped copy is dropped after the last
        for p, _ in todo:
            left[p] = left.get(p, 0) + 1
        refs: dict[Path, Any] = {}
        inflight: dict[Any, tuple[list[tuple[Path, str]], int]] = {}
        ended: set[str] = set()

        def end(unit: tuple[Path, str], rec: dict[str, Any]) -> None:
            if rec["unit"] in ended:  # never twice (a unit is submitted again only when its batch was lost)
                return
            ended.add(rec["unit"])
            finish(rec)
            left[unit[0]] -= 1
            if not left[unit[0]]:
                refs.pop(unit[0], None)

        def submit(units: list[tuple[Path, str]], attempt: int) -> None:
            order = list(dict.fromkeys(p for p, _ in units))
            for p in order:
                if p not in refs:
                    refs[p] = ray.put(read_input(p))
            spec = [(str(p.relative_to(folder)), e, str(p), order.index(p)) for p, e in units]
            inflight[task.remote(shared, spec, *(refs[p] for p in order))] = (units, attempt)
            info["tasks"] += 1

        while queue or inflight:
            while queue and len(inflight) < 2 * cpus:
                submit(*queue.popleft())
            ready, _ = ray.wait(list(inflight), num_returns=1, timeout=NO_CPU_S)
            if not ready:
                if ray.cluster_resources().get("CPU", 0) > 0:
                    continue
                for units, _ in inflight.values():  # every node with a CPU is gone: nothing will run them
                    for u in units:
                        end(u, _failed(u, ids[u], "ray", RuntimeError(f"no CPU left in the cluster for {NO_CPU_S:g} s")))
                for units, _ in queue:
                    for u in units:
                        end(u, _failed(u, ids[u], "ray", RuntimeError(f"no CPU left in the cluster for {NO_CPU_S:g} s")))
                break
            units, attempt = inflight.pop(ready[0])
            try:
                results = ray.get(ready[0])
            except retryable as exc:  # the node or worker is gone, not the unit's fault
                info["lost"] += 1
                why = f"{type(exc).__name__}: {str(exc).strip().splitlines()[0] if str(exc).strip() else ''}".rstrip(": ")
                for u in units:
                    if attempt < ATTEMPTS:
                        info["retried"].append({"unit": ids[u], "attempt": attempt + 1, "error": why})
                        queue.append(([u], attempt + 1))
                    else:
                        end(u, _failed(u, ids[u], "ray", exc))
                continue
            except rex.RayTaskError as exc:  # raised outside the pipeline's own error handling: not retried
                cause = exc.cause if getattr(exc, "cause", None) is not None else exc
                for u in units:
                    end(u, _failed(u, ids[u], "ray", cause))
                continue
            for u, (rec, files) in zip(units, results, strict=True):
                if rec["status"] == "done":
                    try:
                        land(work, rec, files)
                    except (OSError, ValueError) as exc:  # the driver could not write it: not done
                        rec = _failed(u, rec["unit"], "land", exc, rec.get("node"))
                info["nodes"][rec.get("node") or "?"] = info["nodes"].get(rec.get("node") or "?", 0) + 1
                end(u, rec)
    finally:
        if started:
            ray.shutdown()
    return info
