"""rwsdk.conformance: the checks every plugin must pass, shipped with rwsdk so plugin authors run them.

Three ways to run the same checks::

    rwsdk check panda --json                                   # CLI, exit 1 on failure
    pytest --pyargs rwsdk.conformance --rwsdk-plugin panda     # the pytest11 plugin
    report = rwsdk.conformance.run_checks("panda")             # structured results

Checks are plain functions with stable ids (``embodiment.fk_deterministic``), selected by the plugin's
kind and capabilities (see :mod:`rwsdk.conformance.declaration`; hands and humanoids: the
:class:`FrameKinematics` adapter of :mod:`rwsdk.conformance.frames`). Importing this package is light:
robot and simulation libraries load inside the checks.
"""

from rwsdk.conformance.declaration import KNOWN_CAPABILITIES, Declaration, Sample, read_declaration
from rwsdk.conformance.frames import FrameKinematics
from rwsdk.conformance.registry import Check, CheckFailed, CheckSkipped, all_checks, check, checks_for
from rwsdk.conformance.results import STATUSES, CheckResult, Report
from rwsdk.conformance.runner import find_kind, run_checks

__all__ = [
    "KNOWN_CAPABILITIES",
    "STATUSES",
    "Check",
    "CheckFailed",
    "CheckResult",
    "CheckSkipped",
    "Declaration",
    "FrameKinematics",
    "Report",
    "Sample",
    "all_checks",
    "check",
    "checks_for",
    "find_kind",
    "read_declaration",
    "run_checks",
]
