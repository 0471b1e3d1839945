"""Contact-aware retargeting of the bundled real TACO grasp onto five dexterous hands.

    python examples/hand_contact_taco.py [OUT_DIR]

The take's "right" hand is a left hand's mirror image (the hoi_npz reader warns), so the demo is reflected first
(``rwsdk.embodiments.hand.reflect.reflected``: every hand-object distance is kept). Each hand is retargeted with
and without ``contact=True``; the contact numbers come from its ``hand_metrics``. With OUT_DIR the reflected demo is
also written as a native rwsdk file (mesh embedded), the input ``rwsdk run`` takes with
``[retarget] hand_options = { contact = true }``.
"""

from __future__ import annotations

import sys
import warnings
from importlib.resources import files
from pathlib import Path

import rwsdk
from rwsdk.embodiments.hand.reflect import reflected

TAKE = files("rwsdk") / "samples" / "taco_20231104_010" / "taco_20231104_010.npz"
HANDS = ("allegro-right", "shadow-right", "inspire-right", "ability-right", "dex3-right")


def main(out: Path | None = None) -> None:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)  # the reader's mirror-image note, which is why we reflect
        demo = reflected(rwsdk.load_demo(str(TAKE)))
    if out is not None:
        out.mkdir(parents=True, exist_ok=True)
        rwsdk.save(demo, out / "taco_reflected.npz")
        print(f"wrote {out / 'taco_reflected.npz'}")
    head = ("contact frames", "tip-surface mean/max [mm]", "penetration max [mm]", "palm moved max [mm]")
    print(f"{'hand':14s} {head[0]:>14s} {head[1]:>26s} {head[2]:>21s} {head[3]:>20s}")
    for name in HANDS:
        try:
            hand = rwsdk.get_plugin("embodiment", name)
            m = hand.retarget(demo, contact=True).metadata["hand_metrics"]
        except rwsdk.errors.MissingDependencyError as exc:  # the wheel shipping this hand's model is not installed
            print(f"{name:14s} skipped: {exc}")
            continue
        print(
            f"{name:14s} {m['contact_frames']:14d} {1e3 * m['tip_surface_mean_m']:13.2f} / {1e3 * m['tip_surface_max_m']:5.2f} "
            f"{1e3 * m['object_penetration_max_m']:21.2f} {1e3 * m['palm_offset_max_m']:20.1f}"
        )


if __name__ == "__main__":
    main(Path(sys.argv[1]) if len(sys.argv) > 1 else None)
