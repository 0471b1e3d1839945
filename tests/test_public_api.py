"""The library face: a typed public API, and an import that stays light."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import rwsdk

HEAVY = ("pinocchio", "mujoco", "placo", "pink", "mink", "coal", "trimesh", "scipy.spatial", "matplotlib", "qpsolvers")


def test_import_rwsdk_imports_no_solver_simulator_or_mesh_library():
    code = "import json, sys, rwsdk; print(json.dumps(sorted(m for m in sys.modules)))"
    mods = set(json.loads(subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout))
    loaded = [h for h in HEAVY if h in mods]
    assert loaded == [], f"import rwsdk pulled in {loaded}"


def test_all_names_exist_and_package_is_typed():
    for name in rwsdk.__all__:
        assert hasattr(rwsdk, name), name
    assert (Path(rwsdk.__file__).parent / "py.typed").is_file()
    assert rwsdk.__version__.count(".") == 2


def test_errors_form_one_family():
    import inspect

    from rwsdk import errors

    classes = [c for _, c in inspect.getmembers(errors, inspect.isclass) if c.__module__ == errors.__name__]
    assert len(classes) > 10
    assert all(issubclass(c, errors.RwsdkError) for c in classes)
