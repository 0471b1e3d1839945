"""HOT3D reader on modified copies of the real excerpt: other recordings' shapes and malformed files."""

from __future__ import annotations

import json
import shutil
import warnings
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest

import rwsdk
from rwsdk.errors import FileFormatError, ValidationError

DATA = Path(__file__).resolve().parents[3] / "tests" / "data" / "hot3d"
NAME = "P0003_c701bd11"
HANDS = "umetrack_hand_pose_trajectory.jsonl"
OBJECTS = "dynamic_objects.csv"


def copy_recording(root: Path, library: bool = True) -> Path:
    """tests/data/hot3d copied under ``root`` (writable): root/P0003_c701bd11 [+ root/object_library]."""
    rec = root / NAME
    shutil.copytree(DATA / NAME, rec)
    if library:
        shutil.copytree(DATA / "object_library", root / "object_library")
    return rec


def edit_lines(path: Path, fn: Callable[[list[str]], list[str]]) -> None:
    path.write_text("".join(fn(path.read_text().splitlines(keepends=True))))


def edit_hand_records(path: Path, fn: Callable[[int, dict], dict | None]) -> None:
    """Rewrite each jsonl record through ``fn(index, record)``; None drops the line."""
    out = []
    for i, line in enumerate(path.read_text().splitlines()):
        rec = fn(i, json.loads(line))
        if rec is not None:
            out.append(json.dumps(rec) + "\n")
    path.write_text("".join(out))


def set_field(line: str, k: int, value: str) -> str:
    fields = line.rstrip("\n").split(",")
    fields[k] = value
    return ",".join(fields) + "\n"


def load(rec: Path, **options) -> rwsdk.HOIDemo:
    return rwsdk.load_demo(rec, reader="hot3d", **options)


def test_dropped_hand_lines_leave_invalid_frames(tmp_path: Path) -> None:
    rec = copy_recording(tmp_path)
    # line i is capture instant i // 2 (even: the RGB camera's timestamp, odd: the SLAM cameras' 90 us later)
    edit_hand_records(rec / HANDS, lambda i, r: None if 10 <= i < 20 else r)
    with pytest.warns(UserWarning, match="mask True on 5 frames where some hand has no pose"):
        union = load(rec)
    assert union.num_frames == 34  # the objects still have those timestamps
    for h in union.hands:
        assert h.num_valid == 29 and not h.valid[5:10].any()
        assert np.isnan(h.keypoints[5:10]).all() and np.isnan(h.wrist_pose[5:10]).all()
        assert np.isfinite(h.keypoints[10:]).all()
    on_hands = load(rec, align="hands", use_masks=False)
    assert on_hands.num_frames == 29 and all(o.valid.all() for o in on_hands.objects)
    # 68 samples: 29 later views of a kept instant, 10 of the other 39 off the timeline
    assert any("10 of 39 samples at timestamps off the timeline dropped" in c for c in on_hands.provenance["conversions"])


def test_hand_missing_on_some_frames_and_mask_disagreement_warns(tmp_path: Path) -> None:
    rec = copy_recording(tmp_path)

    def drop_right(i: int, r: dict) -> dict:
        if 6 <= i < 10 or i == 12:  # instants 3 and 4 wholly, instant 6 at the RGB camera's time only
            del r["hand_poses"]["1"]
        return r

    slam_view = json.loads((rec / HANDS).read_text().splitlines()[13])["hand_poses"]["1"]["wrist_xform"]["t_xyz"]
    edit_hand_records(rec / HANDS, drop_right)
    with pytest.warns(UserWarning, match="mask True on 2 frames"):
        demo = load(rec)
    assert demo.hand("left").num_valid == 34 and demo.hand("right").num_valid == 32
    assert not demo.hand("right").valid[3:5].any()
    assert demo.hand("right").valid[6] and np.array_equal(demo.hand("right").keypoints[6, 0], slam_view)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert load(rec, use_masks=False).hand("right").num_valid == 32


def test_only_one_hand(tmp_path: Path) -> None:
    rec = copy_recording(tmp_path)
    edit_hand_records(rec / HANDS, lambda i, r: {**r, "hand_poses": {"1": r["hand_poses"]["1"]}})
    (rec / "masks" / "mask_hand_pose_available.csv").unlink()
    demo = load(rec)
    assert [(h.side, h.num_valid) for h in demo.hands] == [("right", 34)]
    assert "hand 0 (left): no samples, no track" in demo.provenance["conversions"]


def test_mask_false_with_both_hands_present_marks_both_invalid(tmp_path: Path) -> None:
    rec = copy_recording(tmp_path)
    slam = json.loads((rec / HANDS).read_text().splitlines()[3])["timestamp_ns"]  # instant 1, SLAM cameras
    edit_lines(
        rec / "masks" / "mask_hand_pose_available.csv",
        lambda ls: [x.replace("True", "False") if x.startswith(f"{slam},") else x for x in ls],
    )
    demo = load(rec)  # a frame's mask is the AND over its instant's camera timestamps
    assert [h.num_valid for h in demo.hands] == [33, 33] and not demo.hand("left").valid[1]


def test_confidence_zero_is_invalid_and_out_of_range_is_refused(tmp_path: Path) -> None:
    rec = copy_recording(tmp_path)

    def conf(i: int, r: dict) -> dict:
        if i == 2:
            r["hand_poses"]["0"]["hand_confidence"] = 0.0
        return r

    edit_hand_records(rec / HANDS, conf)
    demo = load(rec, use_masks=False)
    assert demo.hand("left").num_valid == 33 and demo.hand("left").confidence[1] == 0.0  # line 2: instant 1
    edit_hand_records(rec / HANDS, lambda i, r: (r["hand_poses"]["1"].update(hand_confidence=1.5), r)[1] if i == 7 else r)
    with pytest.raises(FileFormatError, match=r"umetrack_hand_pose_trajectory.jsonl: line 8: hand 1 hand_confidence"):
        load(rec)


def shift_object(rec: Path, uid: str, ns: int) -> None:
    """Every sample of object ``uid`` ``ns`` later in dynamic_objects.csv."""
    header, *rows = (rec / OBJECTS).read_text().splitlines(keepends=True)
    new = []
    for r in rows:
        f = r.split(",")
        if f[0] == uid:
            f[1] = str(int(f[1]) + ns)
        new.append(",".join(f))
    (rec / OBJECTS).write_text(header + "".join(new))


def test_object_timestamps_differing_from_the_hands(tmp_path: Path) -> None:
    rec = copy_recording(tmp_path)
    shifted = "265826671143948"  # mouse
    original = load(rec, use_masks=False).object("mouse")
    shift_object(rec, shifted, 500)  # 500 ns later: the same capture instant (within 1 ms)
    near = load(rec, use_masks=False)
    assert near.num_frames == 34 and np.array_equal(near.object("mouse").poses, original.poses)
    shift_object(rec, shifted, 10_000_000 - 500)  # 10 ms later: other instants
    demo = load(rec, use_masks=False)
    assert demo.num_frames == 68
    mouse = demo.object("mouse")
    assert mouse.valid.sum() == 34 and np.isnan(mouse.poses[~mouse.valid]).all()
    assert all(h.num_valid == 34 for h in demo.hands) and all(o.valid.sum() == 34 for o in demo.objects)
    assert not (mouse.valid & demo.hand("left").valid).any()  # never interpolated onto the hand frames
    on_hands = load(rec, align="hands", use_masks=False)
    assert on_hands.num_frames == 34 and not on_hands.object("mouse").valid.any()
    assert any(c.startswith(f"object {shifted}: 68 of 68 samples") for c in on_hands.provenance["conversions"])
    shift_object(rec, shifted, -8_000_000)  # 2 ms after the hands: a union of two clocks, steps 2 ms and 31 ms
    with pytest.raises(FileFormatError, match=r"irregular clock, frame 0 .* and frame 1 .* 2 ms apart.*align='hands'"):
        load(rec, use_masks=False)
    assert load(rec, align="hands", use_masks=False).num_frames == 34


def test_fewer_objects_and_unknown_uid(tmp_path: Path) -> None:
    rec = copy_recording(tmp_path)
    edit_lines(rec / OBJECTS, lambda ls: [x for x in ls if not x.startswith("228358276546933,")])
    edit_lines(rec / OBJECTS, lambda ls: [x.replace("223371871635142,", "999,", 1) for x in ls])
    demo = load(rec)
    assert len(demo.objects) == 5 and "999" in [o.name for o in demo.objects]
    assert demo.object("999").tags == () and demo.object("999").mesh is None


def test_object_library_option_parent_sibling_and_absent(tmp_path: Path) -> None:
    rec = copy_recording(tmp_path / "a" / "sub", library=False)
    shutil.copytree(DATA / "object_library", tmp_path / "a" / "object_library")
    assert load(rec).provenance["object_library_source"] == "sibling of the recording's parent"
    demo = load(rec, object_library=DATA / "object_library")
    assert demo.provenance["object_library_source"] == "option" and demo.object("mouse").mesh is not None
    with pytest.raises(FileFormatError, match="object_library option"):
        load(rec, object_library=tmp_path / "nowhere")
    bare = copy_recording(tmp_path / "b", library=False)
    with pytest.warns(UserWarning, match="no object_library"):
        demo = load(bare)
    assert demo.provenance["object_library"] is None and all(o.name == o.uid and o.mesh is None for o in demo.objects)


def test_quest3_world_is_rotated_y_up_to_z_up(tmp_path: Path) -> None:
    rec = copy_recording(tmp_path)
    aria = load(rec)
    (rec / "metadata.json").write_text(json.dumps({"headset": "Quest3"}))
    quest = load(rec)
    R = np.array([[1.0, 0, 0], [0, 0, -1.0], [0, 1.0, 0]])
    np.testing.assert_allclose(quest.hand("left").keypoints, aria.hand("left").keypoints @ R.T, atol=1e-15)
    np.testing.assert_allclose(quest.object("mouse").poses[:, :3, :3], R @ aria.object("mouse").poses[:, :3, :3], atol=1e-15)
    assert "y up" in quest.provenance["frame_read"] and any("R_x(+90 deg)" in c for c in quest.provenance["conversions"])
    (rec / "metadata.json").unlink()
    with pytest.raises(FileFormatError, match="world_up"):
        load(rec)
    assert load(rec, world_up="z").num_frames == 34


def test_quaternions_renormalised_within_tolerance_refused_beyond(tmp_path: Path) -> None:
    rec = copy_recording(tmp_path)

    def scale(factor: float) -> Callable[[int, dict], dict]:
        def fn(i: int, r: dict) -> dict:
            if i == 4:
                q = r["hand_poses"]["0"]["wrist_xform"]["q_wxyz"]
                r["hand_poses"]["0"]["wrist_xform"]["q_wxyz"] = [v * factor for v in q]
            return r

        return fn

    edit_hand_records(rec / HANDS, scale(1.0005))
    demo = load(rec)
    note = next(c for c in demo.provenance["conversions"] if c.startswith("quaternions"))
    assert "1 off unit norm" in note and "5.00e-04" in note
    R = demo.hand("left").wrist_pose[4, :3, :3]
    np.testing.assert_allclose(R.T @ R, np.eye(3), atol=1e-12)
    edit_hand_records(rec / HANDS, scale(1.01))
    with pytest.raises(FileFormatError, match=r"line 5: quaternion \(w, x, y, z\) has norm 1.010"):
        load(rec)


@pytest.mark.parametrize(
    ("target", "edit", "message"),
    [
        (HANDS, lambda ls: ls[:29] + [ls[29][: len(ls[29]) // 2] + "\n"] + ls[30:], r"jsonl: line 30: invalid JSON"),
        (HANDS, lambda ls: ls[:5] + [ls[4]] + ls[5:], r"lines 5 and 6: timestamps not strictly increasing"),
        (
            HANDS,
            lambda ls: ls[:2] + [ls[2].replace('"joint_angles": [', '"joint_angles": [0.1, ', 1)] + ls[3:],
            r"line 3: hand 0 joint_angles must be a list of 22",
        ),
        (
            OBJECTS,
            lambda ls: ls[:7] + [ls[7].rsplit(",", 1)[0] + "\n"] + ls[8:],
            r"dynamic_objects.csv: line 8: 8 fields, expected 9",
        ),
        (OBJECTS, lambda ls: ls[:3] + [set_field(ls[3], 2, "nan")] + ls[4:], r"line 4: pose holds NaN"),
        (OBJECTS, lambda ls: ls[:9] + [set_field(ls[9], 3, "abc")] + ls[10:], r"line 10: a pose field is not a number"),
        (OBJECTS, lambda ls: ["uid,t\n"] + ls[1:], r"line 1: header"),
        (OBJECTS, lambda ls: ls[:20] + [ls[1]] + ls[20:], r"lines 2 and 21: object 223371871635142 has two poses at timestamp"),
        (
            "masks/mask_hand_pose_available.csv",
            lambda ls: ls[:2] + [ls[2].replace("True", "maybe")] + ls[3:],
            r"line 3: mask 'maybe'",
        ),
    ],
    ids=[
        "truncated-jsonl",
        "duplicate-timestamp",
        "22-angles",
        "short-csv-row",
        "nan-csv",
        "text-csv",
        "bad-header",
        "duplicate-object-sample",
        "bad-mask",
    ],
)
def test_malformed_files_name_file_and_line(tmp_path: Path, target: str, edit: Callable, message: str) -> None:
    rec = copy_recording(tmp_path)
    edit_lines(rec / target, edit)
    with pytest.raises(FileFormatError, match=message) as err:
        load(rec)
    assert Path(err.value.path).name == Path(target).name


def test_nan_in_hand_json_is_refused(tmp_path: Path) -> None:
    rec = copy_recording(tmp_path)
    edit_hand_records(
        rec / HANDS,
        lambda i, r: (r["hand_poses"]["1"]["wrist_xform"]["t_xyz"].__setitem__(1, float("nan")), r)[1] if i == 11 else r,
    )
    with pytest.raises(FileFormatError, match=r"line 12: hand 1 wrist_xform.t_xyz holds NaN"):
        load(rec)


def test_missing_files_and_bad_options(tmp_path: Path) -> None:
    rec = copy_recording(tmp_path)
    (rec / "umetrack_hand_user_profile.json").unlink()
    with pytest.raises(FileFormatError, match=r"umetrack_hand_user_profile\.json: no such file"):
        load(rec)
    empty = tmp_path / "empty"
    empty.mkdir()
    with pytest.raises(FileFormatError, match="holds neither"):
        rwsdk.load_demo(empty, reader="hot3d")
    with pytest.raises(ValidationError, match="options"):
        load(copy_recording(tmp_path / "c"), interpolate=True)


def test_profile_with_another_layout_is_refused(tmp_path: Path) -> None:
    rec = copy_recording(tmp_path)
    path = rec / "umetrack_hand_user_profile.json"
    doc = json.loads(path.read_text())
    doc["hand_model"]["landmark_rest_bone_indices"][0] = [7, 7, 7]
    path.write_text(json.dumps(doc))
    with pytest.raises(FileFormatError, match="landmark bone binding"):
        load(rec)
    del doc["hand_model"]["joint_rest_positions"]
    path.write_text(json.dumps(doc))
    with pytest.raises(FileFormatError, match="hand_model has no 'joint_rest_positions'"):
        load(rec)


def test_object_rows_out_of_time_order_are_sorted_and_said(tmp_path: Path) -> None:
    rec = copy_recording(tmp_path)
    original = load(rec)
    edit_lines(rec / OBJECTS, lambda ls: ls[:1] + ls[:0:-1])
    demo = load(rec)
    for o in original.objects:
        assert np.array_equal(demo.object(o.name).poses, o.poses)
    assert sum("rows not in time order" in c for c in demo.provenance["conversions"]) == 6
