"""The canonical-actions stage: made once, validated, recorded, consumed by every embodiment kind."""

from __future__ import annotations

import runpy
from importlib import metadata
from pathlib import Path

import numpy as np
import pytest

import rwsdk
from rwsdk.errors import PluginNotFoundError, ValidationError

ROOT = Path(__file__).resolve().parents[1]
HOT3D = ROOT / "tests" / "data" / "hot3d" / "P0003_c701bd11"


def _demo() -> rwsdk.HOIDemo:
    return rwsdk.canonicalize(rwsdk.generate_pick_and_place(seed=3))[0]


def test_actions_hold_the_estimators_grasp_and_say_who_made_it() -> None:
    demo = _demo()
    actions = rwsdk.canonical_actions(demo, hands=["right"], estimator_options={"approach_straight": True})
    direct = rwsdk.get_plugin("estimator", "robowheel_grasp").estimate(demo, side="right", approach_straight=True)
    grasp = actions.grasp("right", "test")
    assert np.array_equal(grasp.ee_poses, direct.ee_poses, equal_nan=True) and np.array_equal(grasp.closure, direct.closure)
    rec = actions.provenance["grasp_estimators"]["right"]
    expected = {"name": "robowheel_grasp", "distribution": "rwsdk-grasp", "options": {"approach_straight": True}}
    assert rec == {**expected, "version": metadata.version("rwsdk-grasp")}
    assert actions.frame == "canonical" and actions.num_frames == demo.num_frames


def test_a_world_demo_is_canonicalized_first() -> None:
    world = rwsdk.generate_pick_and_place(seed=3)
    actions = rwsdk.canonical_actions(world, hands=())
    assert actions.frame == "canonical" and not actions.grasps
    np.testing.assert_allclose(actions.demo.hands[0].keypoints, _demo().hands[0].keypoints, atol=1e-12)


def test_bad_inputs_are_typed_errors() -> None:
    demo = _demo()
    with pytest.raises(ValidationError, match="hands"):
        rwsdk.canonical_actions(demo, hands=["middle"])
    with pytest.raises(PluginNotFoundError, match="no_such"):
        rwsdk.canonical_actions(demo, grasp_estimator="no_such")
    with pytest.raises(ValidationError, match="HOIDemo"):
        rwsdk.canonical_actions(np.zeros((3, 21, 3)))  # type: ignore[arg-type]
    actions = rwsdk.canonical_actions(demo, hands=["right"])
    with pytest.raises(ValidationError, match="already made"):
        rwsdk.canonical_actions(actions)  # type: ignore[arg-type]
    wrong_side = {"left": actions.grasp("right", "test")}
    with pytest.raises(ValidationError, match=r"grasps\['left'\]"):
        rwsdk.CanonicalActions(demo, wrong_side)
    world = rwsdk.generate_pick_and_place(seed=3)
    with pytest.raises(ValidationError, match="frame"):
        rwsdk.CanonicalActions(world, {"right": actions.grasp("right", "test")})


def test_every_kind_retargets_the_same_actions() -> None:
    """One set of actions, four embodiment kinds; the arm reads the gripper actions, the others the hand keypoints."""
    actions = rwsdk.canonical_actions(rwsdk.load_demo(HOT3D), hands=["right"])
    names = {"panda": "arm", "allegro-right": "hand", "ur5e-inspire-right": "arm+hand", "g1": "humanoid"}
    for name, kind in names.items():
        emb = rwsdk.get_embodiment(name)
        assert emb.info()["kind"] == kind
        options = {"floor_z": -0.9} if kind == "humanoid" else {}
        traj = emb.retarget(actions, hand="right", **options)
        assert traj.num_frames == actions.num_frames and np.isfinite(traj.q).all(), name
    assert rwsdk.get_embodiment("panda").retarget(actions).metadata["grasp"] == dict(actions.grasps["right"].metadata)


def test_example_runs(capsys: pytest.CaptureFixture[str]) -> None:
    runpy.run_path(str(ROOT / "examples" / "canonical_actions.py"), run_name="__main__")
    out = capsys.readouterr().out
    assert "by robowheel_grasp (rwsdk-grasp" in out and "allegro-right: 34 frames" in out


def test_retarget_many_makes_each_set_of_actions_once(monkeypatch: pytest.MonkeyPatch) -> None:
    """Arms with the same grasp options share one estimator run; so100's [grasp] defaults get their own; a hand none."""
    from rwsdk import retargeting

    calls: list[dict] = []
    real = retargeting.canonical_actions

    def counting(demo, **kwargs):
        calls.append(kwargs)
        return real(demo, **kwargs)

    monkeypatch.setattr(retargeting, "canonical_actions", counting)
    demo = _demo()
    outcomes = retargeting.retarget_many(demo, ["panda", "ur5e", "so100", "allegro-right"])
    assert [o.error for o in outcomes] == [None] * 4
    assert [c["hands"] for c in calls] == [("right",), ("right",), ()]  # panda = ur5e, so100, the hand
    assert calls[1]["estimator_options"] == {"approach_straight": True}  # so100's spec default
    alone = rwsdk.retarget(demo, "ur5e")
    np.testing.assert_array_equal(outcomes[1].trajectory.q, alone.q)
