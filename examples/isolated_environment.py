"""A library rwsdk's environment cannot hold, in an isolated environment: numpy 1.26 beside rwsdk's numpy 2.

    python examples/isolated_environment.py [CACHE_DIR]

The first run builds the venv (``python -m venv`` + one pinned wheel from the index pip is configured with: 21 s on
this project's shared 2-core machine); the next runs find it by its marker and only probe the interpreter (the whole
script then took 1.3 s). A worker runs there and answers
through a JSON file, the way the MediaPipe estimator and the LeRobot loader talk to theirs.
"""

from __future__ import annotations

import json
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

from rwsdk.plugins.isolated_env import EnvSpec, PipInstall, ensure_environment

SPEC = EnvSpec(
    name="example-numpy-1.26.4",
    installs=(PipInstall(("numpy==1.26.4",)),),  # --no-deps --only-binary=:all:: exactly this wheel
    check="import numpy; print(numpy.__version__)",
    check_fields=("numpy",),
    pythons=((3, 9), (3, 10), (3, 11), (3, 12)),  # numpy 1.26.4 has wheels for these
    python_note="numpy 1.26.4 has wheels for those only",
)

WORKER = """
import json, sys
import numpy
a = numpy.asarray(json.load(open(sys.argv[1])))
json.dump({"numpy": numpy.__version__, "sum": float(a.sum())}, open(sys.argv[2], "w"))
"""


def main(cache_dir: str | None = None) -> None:
    env = ensure_environment(SPEC, cache_dir)  # IsolatedEnvironmentError naming the step if a step fails
    print(f"environment {env.path.name}: numpy {env.record['numpy']}, built in {env.record['build_seconds']} s")
    with tempfile.TemporaryDirectory() as tmp:
        inp, out = Path(tmp) / "in.json", Path(tmp) / "out.json"
        inp.write_text(json.dumps(np.arange(10.0).tolist()))
        subprocess.run([str(env.python), "-I", "-c", WORKER, str(inp), str(out)], check=True, timeout=120)
        answer = json.loads(out.read_text())
    print(f"worker: numpy {answer['numpy']}, sum {answer['sum']}; this process: numpy {np.__version__}")


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else None)
