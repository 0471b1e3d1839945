"""Source of deliberately broken plugins, each breaking exactly one conformance rule.

Written as real distributions into a temporary site directory by the meta-tests. ``BASE`` is a conforming
UR5e (MJCF, so the MuJoCo checks run too): the first-party embodiment plus the two fixes it lacks
(pickling by name, a typed error for a non-GraspAction). Every broken embodiment derives from it.
``HAND_BASE`` is a conforming Allegro right hand, checked through the ``frame_kinematics`` capability.
"""

BASE = '''
import functools, itertools
import numpy as np
from rwsdk.core.grasp import GraspAction
from rwsdk.errors import ValidationError
from rwsdk_arms import robots_dir
from rwsdk.embodiments.arm import ArmEmbodiment
from rwsdk.embodiments.spec import load_spec


def make(cls):
    return cls(load_spec(robots_dir() / "ur5e"))


class Good(ArmEmbodiment):
    """A conforming UR5e under another entry-point name."""

    entry = "good_arm"

    def __init__(self, spec):
        super().__init__(spec)
        self.name = self.entry

    def __reduce__(self):
        return (make, (type(self),))

    def info(self):
        return {**super().info(), "id": self.name}

    def retarget_actions(self, grasp, **kw):
        if not isinstance(grasp, GraspAction):
            raise ValidationError(f"{self.name}.retarget_actions.grasp", "a GraspAction", type(grasp).__name__)
        return super().retarget_actions(grasp, **kw)
'''

EMBODIMENTS = {
    # entry-point name: (class body, the one check it must fail)
    "good_arm": ("class Plugin(Good):\n    entry = 'good_arm'\n", None),
    "wrong_joint_order": (
        "class Plugin(Good):\n    entry = 'wrong_joint_order'\n"
        "    def info(self):\n        i = super().info()\n        return {**i, 'joints': i['joints'][::-1]}\n",
        "embodiment.joint_order",
    ),
    "limits_violated": (
        "import dataclasses\n"
        "class Plugin(Good):\n    entry = 'limits_violated'\n"
        "    def retarget_actions(self, grasp, **kw):\n"
        "        t = super().retarget_actions(grasp, **kw)\n"
        "        q = t.q.copy()\n"
        "        bad = ~np.asarray(t.converged)\n"
        "        q[bad, : self.model.nq] = self.model.upper + 0.5  # 'extrapolates' past the joint limits\n"
        "        return dataclasses.replace(t, q=q)\n",
        "embodiment.unreachable_within_limits",
    ),
    "fk_nondeterministic": (
        "class Plugin(Good):\n    entry = 'fk_nondeterministic'\n"
        "    @functools.cached_property\n"
        "    def model(self):\n"
        "        m = ArmEmbodiment.model.func(self)\n"
        "        fk, calls = m.fk, itertools.count()\n"
        "        def noisy(q):\n"
        "            T = fk(q).copy()\n"
        "            T[:3, 3] += 1e-13 * (next(calls) % 7)\n"
        "            return T\n"
        "        m.fk = noisy\n"
        "        return m\n",
        "embodiment.fk_deterministic",
    ),
    "wrong_jacobian": (
        "class Plugin(Good):\n    entry = 'wrong_jacobian'\n"
        "    @functools.cached_property\n"
        "    def model(self):\n"
        "        m = ArmEmbodiment.model.func(self)\n"
        "        jac = m.jacobian\n"
        "        m.jacobian = lambda q: np.vstack([jac(q)[:3], -jac(q)[3:]])  # angular part sign flipped\n"
        "        return m\n",
        "embodiment.jacobian_fd",
    ),
    "missing_licence": (
        "class Plugin(Good):\n    entry = 'missing_licence'\n"
        "    def info(self):\n        return {**super().info(), 'licence': ''}\n",
        "embodiment.licence_provenance",
    ),
    "bad_spec": (
        "class Plugin(Good):\n    entry = 'bad_spec'\n"
        "    def info(self):\n        return {**super().info(), 'kind': 'robot', 'maker': '', 'tags': 'arm', 'dof': 6.0}\n",
        "embodiment.spec_valid",
    ),
    "home_outside_limits": (
        "class Plugin(Good):\n    entry = 'home_outside_limits'\n"
        "    def info(self):\n        i = super().info()\n        return {**i, 'home': [10.0] * len(i['home'])}\n",
        "embodiment.neutral_within_limits",
    ),
    "untyped_errors": (
        "class Plugin(Good):\n    entry = 'untyped_errors'\n"
        "    def retarget(self, demo, **kw):\n"
        "        return {'canonical': super().retarget}[demo.frame](demo, **kw)  # KeyError for another frame\n",
        "embodiment.typed_errors",
    ),
    "unpicklable": (
        "class Plugin(Good):\n    entry = 'unpicklable'\n    __reduce__ = object.__reduce__\n"
        "    def __init__(self, spec):\n        super().__init__(spec)\n        self.hook = lambda x: x\n",
        "common.pickle",
    ),
    "tiny_budget": (
        "class Plugin(Good):\n    entry = 'tiny_budget'\n    conformance = {'budget': {'fk_ms': 1e-9}}\n",
        None,  # over budget, but the budget is only enforced when asked (see the meta-tests)
    ),
    "declaration_lies": (
        "class Plugin(Good):\n    entry = 'declaration_lies'\n"
        "    def info(self):  # lists a capability the plugin does not declare (nor have)\n"
        "        i = super().info()\n        return {**i, 'capabilities': [*i['capabilities'], 'frame_kinematics']}\n",
        "common.declaration",
    ),
    "declaration_unknown_check": (
        "class Plugin(Good):\n    entry = 'declaration_unknown_check'\n"
        "    conformance = {'expected_failures': {'embodiment.ik_round_trip': 'misspelt: no such check'}}\n",
        "common.declaration",
    ),
    "pinocchio_mismatch": (
        "class Plugin(Good):\n    entry = 'pinocchio_mismatch'\n"
        "    @functools.cached_property\n"
        "    def model(self):  # FK of a hand-copied chain whose link lengths are 2e-7 too long: not the file's FK\n"
        "        m = ArmEmbodiment.model.func(self)\n"
        "        fk, b = m.fk, m.base_pose[:3, 3].copy()\n"
        "        def scaled(q):\n"
        "            T = fk(q).copy()\n"
        "            T[:3, 3] = b + (1 + 2e-7) * (T[:3, 3] - b)\n"
        "            return T\n"
        "        m.fk = scaled\n"
        "        return m\n",
        "embodiment.pinocchio_model",  # 0.1-0.2 um: over Pinocchio's 1e-9, within MuJoCo's 1e-6
    ),
    "mujoco_ref_offset": (
        "import dataclasses, types\n"
        "from pathlib import Path\n"
        "from rwsdk.embodiments.model_source import resolve\n"
        "class Plugin(Good):\n    entry = 'mujoco_ref_offset'\n"
        "    @functools.cached_property\n"
        "    def model(self):  # its MJCF gives wrist_3 a joint ref (MuJoCo's zero moves by it; Pinocchio ignores it)\n"
        "        src = self.spec.model\n"
        "        path, _ = resolve(src)\n"
        '        meshdir = f\'<compiler angle="radian" meshdir="{path.parent}"/>\'\n'
        "        xml = path.read_text().replace('<compiler angle=\"radian\"/>', meshdir)\n"
        '        xml = xml.replace(\'name="wrist_3_joint"\', \'name="wrist_3_joint" ref="0.01"\', 1)\n'
        "        out = Path(__file__).parent / 'rwtest_ur5e_ref.xml'\n"
        "        out.write_text(xml)\n"
        "        local = dataclasses.replace(src, wheel='', path=out.name, root=out.parent)\n"
        "        return ArmEmbodiment.model.func(types.SimpleNamespace(spec=dataclasses.replace(self.spec, model=local)))\n",
        "embodiment.mujoco_agreement",
    ),
    "trajectory_loses_keys": (
        "import dataclasses\n"
        "class Plugin(Good):\n    entry = 'trajectory_loses_keys'\n"
        "    def retarget_actions(self, grasp, **kw):  # metadata keyed by frame index: JSON makes the keys strings\n"
        "        t = super().retarget_actions(grasp, **kw)\n"
        "        return dataclasses.replace(t, metadata={**t.metadata, 'notes': {0: 'first frame'}})\n",
        "embodiment.trajectory_roundtrip",
    ),
    "stale_expected_failure": (
        "class Plugin(Good):\n    entry = 'stale_expected_failure'\n"
        "    conformance = {'expected_failures': {'embodiment.fk_deterministic': 'was flaky once'}}\n",
        "embodiment.fk_deterministic",  # reported as xpass
    ),
}

HAND_BASE = '''
import dataclasses
import numpy as np
from rwsdk_hands import load_embodiment
from rwsdk.embodiments.hand.embodiment import HandEmbodiment


def make(cls):
    e = load_embodiment("allegro-right")
    return cls(e.spec, e.side)


class GoodHand(HandEmbodiment):
    """A conforming Allegro right hand (``frame_kinematics`` capability) under another entry-point name."""

    entry = "good_hand"

    def __init__(self, spec, side):
        super().__init__(spec, side)
        self.name = self.entry

    def __reduce__(self):
        return (make, (type(self),))

    def info(self):
        return {**super().info(), "id": self.name}
'''

HANDS = {
    "good_hand": ("class Plugin(GoodHand):\n    entry = 'good_hand'\n", None),
    "hand_wrong_jacobian": (
        "class Plugin(GoodHand):\n    entry = 'hand_wrong_jacobian'\n"
        "    def conformance_kinematics(self):\n"
        "        fk = super().conformance_kinematics()\n"
        "        jac = fk.frame_jacobians\n"
        "        fk.frame_jacobians = lambda q: -jac(q)  # sign flipped\n"
        "        return fk\n",
        "embodiment.jacobian_fd",
    ),
    "hand_misses_targets": (
        "class Plugin(GoodHand):\n    entry = 'hand_misses_targets'\n"
        "    def retarget(self, demo, **kw):\n"
        "        t = super().retarget(demo, **kw)\n"
        "        q = t.q.copy()\n"
        "        q[:, :4] = self.rest_pose()[:4]  # one finger never follows its target\n"
        "        return dataclasses.replace(t, q=q)\n",
        "embodiment.ik_roundtrip",
    ),
}

READER = '''
"""A tiny CSV hand format: header 't,x0,y0,z0,...,x20,y20,z20'; an empty row after the time is a missing frame."""
import numpy as np
from pathlib import Path
from rwsdk.core.demo import HOIDemo
from rwsdk.core.hand import HandTrack
from rwsdk.errors import FileFormatError

HERE = Path(__file__).parent


class CsvHands:
    name = "csv_hands"
    invent = False
    untyped = False

    @property
    def conformance(self):
        return {"samples": [{"path": str(HERE / "csv_hands_sample.csv"), "frames": 10, "valid_frames": {"hand:right": 8}}]}

    def sniff(self, path):
        return Path(path).suffix == ".csv" and Path(path).is_file()

    def describe(self):
        return {"format": "csv hands", "frame": "world", "conversions": "none", "quaternion_order": "none"}

    def read(self, path, **options):
        path = Path(path)
        try:
            lines = path.read_text().splitlines()
        except (OSError, UnicodeDecodeError) as exc:
            if self.untyped:
                raise
            raise FileFormatError(path, f"cannot read: {exc}") from None
        if not lines or lines[0].split(",")[0] != "t":
            if self.untyped:
                raise IndexError("header")
            raise FileFormatError(path, "line 1: expected a header starting with 't'")
        t, kp, valid = [], [], []
        for i, line in enumerate(lines[1:], start=2):
            cells = line.split(",")
            try:
                t.append(float(cells[0]))
                vals = [float(c) for c in cells[1:] if c != ""]
            except ValueError:
                raise FileFormatError(path, f"line {i}: not a number") from None
            if len(vals) == 0:
                if self.invent and kp:
                    kp.append(kp[-1]); valid.append(True)  # fills the gap with the previous frame: invented data
                else:
                    kp.append(np.full((21, 3), np.nan)); valid.append(False)
            elif len(vals) == 63:
                kp.append(np.array(vals).reshape(21, 3)); valid.append(True)
            else:
                raise FileFormatError(path, f"line {i}: expected 63 values, got {len(vals)}")
        if not t:
            raise FileFormatError(path, "no frames")
        hand = HandTrack(side="right", timestamps=np.array(t), keypoints=np.array(kp), valid=np.array(valid))
        return HOIDemo(timestamps=np.array(t), hands=(hand,), frame="world", provenance={"reader": self.name})
'''

READERS = {
    "csv_hands": ("class Plugin(CsvHands):\n    name = 'csv_hands'\n", None),
    "csv_invents_frames": (
        "class Plugin(CsvHands):\n    name = 'csv_invents_frames'\n    invent = True\n",
        "reader.no_invented_frames",
    ),
    "csv_untyped_errors": (
        "class Plugin(CsvHands):\n    name = 'csv_untyped_errors'\n    untyped = True\n",
        "reader.malformed_typed_errors",
    ),
}

READERS["csv_sniffs_anything"] = (
    "class Plugin(CsvHands):\n    name = 'csv_sniffs_anything'\n"
    "    def sniff(self, path):\n        return True  # claims every path, foreign or missing\n",
    "reader.sniff_foreign",
)

NATIVE_READER = """
from pathlib import Path

from rwsdk.io.native_reader import NativeReader

HERE = Path(__file__).parent


class Base(NativeReader):
    name = "native_copy"
    conformance = {"samples": [{"path": str(HERE / "rwtest_native_sample.npz")}]}
"""

NATIVE_READERS = {
    "native_copy": ("class Plugin(Base):\n    name = 'native_copy'\n", None),
    "native_loses_precision": (
        "import dataclasses\n"
        "import numpy as np\n"
        "class Plugin(Base):\n    name = 'native_loses_precision'\n"
        "    def read(self, path, **options):  # keypoints pass through float32: 7 digits of 16 kept\n"
        "        demo = super().read(path)\n"
        "        hands = [dataclasses.replace(h, keypoints=h.keypoints.astype(np.float32).astype(float)) for h in demo.hands]\n"
        "        return dataclasses.replace(demo, hands=tuple(hands))\n",
        "reader.native_roundtrip",
    ),
}

SIMULATOR = """
import dataclasses

import numpy as np
from rwsdk_mujoco import MujocoSimulator


class Base(MujocoSimulator):
    name = "good_sim"
"""

SIMULATORS = {
    "good_sim": ("class Plugin(Base):\n    name = 'good_sim'\n", None),
    "sim_state_noop": (
        "class Plugin(Base):\n    name = 'sim_state_noop'\n    def set_state(self, state):\n        pass  # restores nothing\n",
        "simulator.state_restore",
    ),
    "sim_nondeterministic": (
        "class Plugin(Base):\n    name = 'sim_nondeterministic'\n"
        "    def replay(self, embodiment, trajectory, *args, **kw):  # an unseeded generator in the loop\n"
        "        r = super().replay(embodiment, trajectory, *args, **kw)\n"
        "        return dataclasses.replace(r, ee_error_max=r.ee_error_max + np.random.default_rng().uniform(0, 1e-9))\n",
        "simulator.deterministic",
    ),
    "sim_fk_offset": (
        "class Plugin(Base):\n    name = 'sim_fk_offset'\n"
        "    def tcp_pose(self, embodiment, q):  # puts its own 1 mm finger pad on the TCP\n"
        "        pad = np.eye(4)\n        pad[2, 3] = 0.001\n"
        "        return super().tcp_pose(embodiment, q) @ pad\n",
        "simulator.fk_agreement",
    ),
}


ESTIMATOR = """
import dataclasses
import numpy as np
from rwsdk.plugins.registry import get_plugin


@dataclasses.dataclass(frozen=True)
class Closure:
    closure: np.ndarray


class Base:
    name = "closure_est"
    capabilities = frozenset({"demo_input"})

    def estimate(self, demo, side="right", **options):
        g = get_plugin("estimator", "robowheel_grasp").estimate(demo, side=side)
        return Closure(np.asarray(g.closure, float))
"""

ESTIMATORS = {
    "closure_est": ("class Plugin(Base):\n    name = 'closure_est'\n", None),
    "noisy_estimator": (
        "class Plugin(Base):\n    name = 'noisy_estimator'\n"
        "    def estimate(self, demo, side='right', **options):\n"
        "        c = super().estimate(demo, side).closure\n"
        "        return Closure(np.clip(c + np.random.default_rng().uniform(0, 1e-3, len(c)), 0, 1))\n",
        "estimator.deterministic",
    ),
    "batch_est": (
        "class Plugin(Base):\n    name = 'batch_est'\n    capabilities = frozenset({'demo_input', 'batch'})\n"
        "    def estimate_batch(self, demos, **options):\n"
        "        return [self.estimate(d, **options) for d in demos]\n",
        None,
    ),
    "batch_reversed": (
        "class Plugin(Base):\n    name = 'batch_reversed'\n    capabilities = frozenset({'demo_input', 'batch'})\n"
        "    def estimate_batch(self, demos, **options):\n"
        "        return [self.estimate(d, **options) for d in demos][::-1]  # outputs in the wrong order\n",
        "estimator.batch_equals_single",
    ),
    "short_output": (
        "class Plugin(Base):\n    name = 'short_output'\n"
        "    def estimate(self, demo, side='right', **options):\n"
        "        return Closure(super().estimate(demo, side).closure[:-1])  # drops the last frame\n",
        "estimator.output_schema",
    ),
}


VIDEO_ESTIMATOR = """
class Plugin:
    name = "video_unavailable"
    capabilities = frozenset({"sample_input", "batch"})
    conformance = {"samples": [], "unavailable": "its runtime is not installed here"}

    def estimate(self, source, **options):
        raise RuntimeError("never called: the plugin says it cannot run here")

    def estimate_batch(self, sources, **options):
        return [self.estimate(s) for s in sources]
"""

RECORDING_ESTIMATOR = """
from pathlib import Path

import numpy as np
from rwtest_csv_base import CsvHands

HERE = Path(__file__).parent


class Base:
    name = "recording_est"
    capabilities = frozenset({"sample_input"})
    conformance = {"samples": [{"path": str(HERE / "csv_hands_sample.csv"), "frames": 10, "valid_frames": {"hand:right": 8}}]}

    def estimate(self, source, **options):  # the csv sample stands for a recording the estimator turns into a demo
        return CsvHands().read(source)
"""

RECORDING_ESTIMATORS = {
    "recording_est": ("class Plugin(Base):\n    name = 'recording_est'\n", None),
    "recording_noisy": (
        "import dataclasses\n"
        "class Plugin(Base):\n    name = 'recording_noisy'\n"
        "    def estimate(self, source, **options):\n"
        "        demo = super().estimate(source)\n"
        "        h = demo.hands[0]\n"
        "        kp = h.keypoints + np.random.default_rng().normal(0, 1e-4, h.keypoints.shape)\n"
        "        return dataclasses.replace(demo, hands=(dataclasses.replace(h, keypoints=kp),))\n",
        "estimator.deterministic",
    ),
    "recording_loses_detections": (
        "import dataclasses\n"
        "class Plugin(Base):\n    name = 'recording_loses_detections'\n"
        "    def estimate(self, source, **options):\n"
        "        demo = super().estimate(source)\n"
        "        h = demo.hands[0]\n"
        "        lost = h.valid.copy()\n"
        "        lost[np.flatnonzero(lost)[-1]] = False  # the last detection is marked invalid\n"
        "        return dataclasses.replace(demo, hands=(dataclasses.replace(h, valid=lost),))\n",
        "estimator.output_schema",
    ),
}


def sample_csv(frames: int = 10, gaps: tuple[int, ...] = (3, 4), seed: int = 0) -> str:
    """The csv_hands sample: ``frames`` rows, the rows in ``gaps`` empty (missing frames)."""
    import numpy as np

    rng = np.random.default_rng(seed)
    head = "t," + ",".join(f"{a}{i}" for i in range(21) for a in "xyz")
    rows = [head]
    for k in range(frames):
        vals = "" if k in gaps else ",".join(f"{v:.5f}" for v in rng.uniform(-0.1, 0.1, 63))
        rows.append(f"{k / 30:.6f}," + vals)
    return "\n".join(rows) + "\n"
