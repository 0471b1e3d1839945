"""The Ray backend of ``rwsdk run --backend ray [--address ADDR]``: the same units as Ray tasks.

Every task runs :func:`rwsdk_export.pipeline.work.run_unit` and writes its unit directory itself, so on a
multi-node cluster ``out/`` must be on storage every node sees and rwsdk (with its plugins) installed on every
node. The driver alone writes the manifest, as with the local pool.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any

from rwsdk.errors import MissingDependencyError


def run_ray(
    todo: list[tuple[Path, str]],
    shared: dict[str, Any],
    work: Path,
    finish: Callable[[dict[str, Any]], None],
    workers: int,
    address: str | None = None,
) -> None:
    """Submit one task per unit, call ``finish(record)`` as each completes; ``address=None`` starts a local Ray.

    ``workers`` is the number of CPUs of a local instance (ignored when joining a cluster at ``address``).
    """
    try:
        import ray
    except ImportError:
        raise MissingDependencyError("ray", "ray", "rwsdk-export") from None
    from rwsdk_export.pipeline.work import run_unit

    started = not ray.is_initialized()
    if started:
        kw: dict[str, Any] = {"address": address} if address else {"num_cpus": workers}
        ray.init(include_dashboard=False, log_to_driver=False, configure_logging=False, **kw)
    try:
        task = ray.remote(num_cpus=1, max_retries=0)(run_unit)
        pending = [task.remote(shared, str(p), e, str(work)) for p, e in todo]
        while pending:
            ready, pending = ray.wait(pending, num_returns=1)
            finish(ray.get(ready[0]))
    finally:
        if started:
            ray.shutdown()
