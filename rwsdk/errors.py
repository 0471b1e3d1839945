"""One exception family for the whole SDK.

Every error raised on purpose by rwsdk derives from :class:`RwsdkError`, carries the data needed
to debug it as attributes, and has a one-line message that says what was expected and what
arrived. The CLI prints ``str(error)`` on one line and exits non-zero.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence


class RwsdkError(Exception):
    """Base class of every error rwsdk raises on purpose."""


# --- validation of data at construction -------------------------------------------------------


class ValidationError(RwsdkError, ValueError):
    """A field of a core type is not what the conventions require.

    Attributes:
        field: dotted name of the offending field, e.g. ``"HandTrack(right).keypoints"``.
        expected: what the field should be.
        got: what arrived.
        frame_index: first offending frame (time index) when the problem is per frame.
    """

    def __init__(self, field: str, expected: str, got: str, frame_index: int | None = None):
        self.field = field
        self.expected = expected
        self.got = got
        self.frame_index = frame_index
        where = f" at frame {frame_index}" if frame_index is not None else ""
        super().__init__(f"{field}: expected {expected}, got {got}{where}")


class ShapeError(ValidationError):
    """An array has the wrong shape or dtype."""


class NonFiniteError(ValidationError):
    """An array holds NaN or inf where finite values are required."""


class RotationError(ValidationError):
    """A rotation matrix is not proper (orthonormal with det +1) or a pose has a bad last row."""


class QuaternionError(ValidationError):
    """A quaternion is not of unit norm (within tolerance)."""


class TimestampError(ValidationError):
    """Timestamps are not strictly increasing or not finite."""


class LengthMismatchError(ValidationError):
    """Two per-frame arrays that must share a length do not."""


# --- canonical frame ----------------------------------------------------------------------------


class CanonicalFrameError(RwsdkError):
    """The canonical frame cannot be built for this demo (and no fallback applies)."""


class FrameMismatchError(RwsdkError):
    """An operation received a demo in a different frame than it requires."""

    def __init__(self, expected: str, got: str, operation: str):
        self.expected = expected
        self.got = got
        self.operation = operation
        super().__init__(f"{operation} needs a demo in frame {expected!r}, got frame {got!r}")


# --- files ----------------------------------------------------------------------------------------


class FileFormatError(RwsdkError):
    """A file is missing, truncated or does not follow the format it claims.

    Attributes:
        path: the file.
        detail: what is wrong, with a line / row number when known.
    """

    def __init__(self, path: object, detail: str):
        self.path = str(path)
        self.detail = detail
        super().__init__(f"{self.path}: {detail}")


class SchemaVersionError(FileFormatError):
    """A native file was written by a newer schema version than this rwsdk reads."""

    def __init__(self, path: object, found: int, supported: int):
        self.found = found
        self.supported = supported
        super().__init__(
            path,
            f"schema version {found} is newer than the newest this rwsdk reads ({supported}); upgrade rwsdk",
        )


# --- plugins --------------------------------------------------------------------------------------


class PluginError(RwsdkError):
    """Base class for plugin discovery and loading problems."""


class PluginNotFoundError(PluginError, LookupError):
    """No plugin of this kind has this name."""

    def __init__(self, kind: str, name: str, available: Iterable[str]):
        self.kind = kind
        self.name = name
        self.available = sorted(available)
        shown = ", ".join(self.available) or "none installed"
        super().__init__(f"no {kind} plugin named {name!r} (available: {shown})")


class PluginLoadError(PluginError):
    """A plugin was found but failed to import or to validate against its protocol."""

    def __init__(self, kind: str, name: str, distribution: str | None, reason: str):
        self.kind = kind
        self.name = name
        self.distribution = distribution
        self.reason = reason
        dist = f" (from {distribution})" if distribution else ""
        super().__init__(f"{kind} plugin {name!r}{dist} is broken: {reason}")


class DuplicatePluginError(PluginError):
    """Two distributions register the same plugin name in the same group."""

    def __init__(self, kind: str, name: str, distributions: Sequence[str]):
        self.kind = kind
        self.name = name
        self.distributions = list(distributions)
        super().__init__(f"{kind} plugin name {name!r} is claimed by several distributions: " + ", ".join(self.distributions))


class ReaderNotFoundError(PluginError):
    """No installed reader recognises a path."""

    def __init__(self, path: object, tried: Iterable[str]):
        self.path = str(path)
        self.tried = sorted(tried)
        super().__init__(
            f"{self.path}: no installed reader recognises this input "
            f"(tried: {', '.join(self.tried) or 'none'}); pass --reader NAME"
        )

    def with_detail(self, detail: str) -> ReaderNotFoundError:
        """The same error with the reason replaced (e.g. several readers matched)."""
        self.args = (f"{self.path}: {detail}; pass --reader NAME",)
        return self


class MissingDependencyError(RwsdkError, ImportError):
    """An optional dependency is not installed; the message names the pip extra."""

    def __init__(self, module: str, extra: str, distribution: str = "rwsdk"):
        self.module = module
        self.extra = extra
        super().__init__(f"{module} is required for this feature: pip install '{distribution}[{extra}]'")


class MissingModelWheelError(MissingDependencyError):
    """The wheel that ships a robot's model file is neither installed nor fetched; the message says what provides it.

    Attributes:
        wheel: the distribution named by the spec's ``[model] wheel``.
        hint: the command that provides it (``pip install 'rwsdk[models]'``, ``rwsdk models fetch robosuite``, ...).
    """

    def __init__(self, wheel: str, hint: str):
        self.module = wheel
        self.extra = "models"
        self.wheel = wheel
        self.hint = hint
        message = f"the robot model is shipped by the {wheel!r} wheel, which is not installed: {hint}"
        super(MissingDependencyError, self).__init__(message)


# --- kinematics and inverse kinematics ---------------------------------------------------------


class KinematicsError(RwsdkError):
    """A robot model cannot be built or used as asked (bad frame, joint, or chain)."""


class FrameNotFoundError(KinematicsError, LookupError):
    """A frame / body / link name is not in the robot model."""

    def __init__(self, name: str, available: Iterable[str], path: object = None):
        self.name = name
        self.available = sorted(available)
        self.path = None if path is None else str(path)
        where = f" in {self.path}" if self.path else ""
        shown = ", ".join(self.available[:40]) + (" ..." if len(self.available) > 40 else "")
        super().__init__(f"no frame named {name!r}{where} (available: {shown})")


class JointNotFoundError(KinematicsError, LookupError):
    """A joint name is not in the robot model (or is not a 1-DoF joint)."""

    def __init__(self, name: str, available: Iterable[str], path: object = None):
        self.name = name
        self.available = sorted(available)
        self.path = None if path is None else str(path)
        where = f" in {self.path}" if self.path else ""
        super().__init__(f"no 1-DoF joint named {name!r}{where} (available: {', '.join(self.available)})")


class UnsupportedJointError(KinematicsError):
    """A controlled joint has a type the kinematics layer does not handle (e.g. a continuous joint)."""

    def __init__(self, name: str, joint_type: str, detail: str = ""):
        self.name = name
        self.joint_type = joint_type
        super().__init__(f"joint {name!r} has unsupported type {joint_type}" + (f": {detail}" if detail else ""))


class BackendUnavailableError(RwsdkError):
    """An IK backend is not installed or cannot handle this robot model; the message says why."""

    def __init__(self, backend: str, reason: str, available: Iterable[str] = ()):
        self.backend = backend
        self.reason = reason
        self.available = sorted(available)
        shown = f" (available: {', '.join(self.available)})" if self.available else ""
        super().__init__(f"IK backend {backend!r} cannot be used: {reason}{shown}")


class IKCheckError(RwsdkError):
    """An IK result's reported residuals disagree with an independent forward kinematics."""

    def __init__(self, frame_index: int, field: str, reported: float, recomputed: float):
        self.frame_index = frame_index
        self.field = field
        self.reported = reported
        self.recomputed = recomputed
        super().__init__(
            f"IK result frame {frame_index}: reported {field} {reported:.3g} but independent FK gives {recomputed:.3g}"
        )


# --- isolated environments and estimators ---------------------------------------------------------


class IsolatedEnvironmentError(RwsdkError):
    """An isolated environment (:mod:`rwsdk.plugins.isolated_env`) cannot be created or used.

    Attributes:
        env_dir: the environment's directory.
        step: what was being done (``"create venv"``, ``"pip install"``, ``"check imports"``, ...).
        command: the command that failed, as a list of arguments (empty when none ran).
        returncode: its exit status, or None.
        output_tail: the last lines of its output.
    """

    def __init__(self, env_dir: object, step: str, detail: str, command=(), returncode: int | None = None, output_tail=""):
        self.env_dir = str(env_dir)
        self.step = step
        self.command = [str(c) for c in command]
        self.returncode = returncode
        self.output_tail = str(output_tail)
        status = f" exited {returncode}" if returncode is not None else ""
        cmd = f" `{' '.join(self.command)}`{status}:" if self.command else ""
        tail = f" last output: {self.output_tail.strip()}" if self.output_tail.strip() else ""
        super().__init__(f"isolated environment {self.env_dir} ({step}):{cmd} {detail}.{tail}")


class EstimatorEnvironmentError(IsolatedEnvironmentError):
    """An estimator's isolated environment cannot be created or used (the MediaPipe estimator's); catching
    :class:`IsolatedEnvironmentError` catches it too."""


class EstimatorRunError(RwsdkError):
    """An estimator's worker process failed for a reason other than unreadable input."""

    def __init__(self, estimator: str, detail: str, output_tail: str = ""):
        self.estimator = estimator
        self.detail = detail
        self.output_tail = str(output_tail)
        tail = f"; last output: {self.output_tail.strip()}" if self.output_tail.strip() else ""
        super().__init__(f"estimator {estimator!r} failed: {detail}{tail}")
