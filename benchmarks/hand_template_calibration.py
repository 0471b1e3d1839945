"""Hand template calibration benchmark: what ``rwsdk new embodiment --kind hand`` proposes, against the alternatives.

    python benchmarks/hand_template_calibration.py [--out results.json]

For each hand model (the first-party hands' own model files, and hands no first-party plugin ships: robosuite's
Fourier hand, robosuite-models' Schunk SVH), the template generates a plugin into a temporary folder; its spec
is loaded directly (no install) and retargeted over the 621 real frames of the bundled MediaPipe recording. The
fingertip error is measured three ways in the same run, with the same fingertip points:

- ``proposed``: the spec the template wrote (palm frame, wrist placement and scale from the calibration);
- ``identity``: what the template wrote before the calibration (wrist at the palm origin, MANO axes = palm axes,
  scale 1), i.e. what a vendor gets without measuring;
- ``hand_tuned``: the first-party spec's wrist and scale (first-party hands only), the work the calibration replaces.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import tempfile
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
SAMPLE = ROOT / "embodiments/rwsdk-hands/tests/data/mediapipe_right_hand/right_hand_keypoints.npy"
HANDS = {  # name -> (wheel, path of the model file in it, first-party embodiment or None)
    "allegro": ("example-robot-data", "cmeel.prefix/share/example-robot-data/robots/allegro_hand_description/urdf/"
                "allegro_right_hand.urdf", "allegro-right"),
    "inspire": ("robosuite", "robosuite/models/assets/grippers/inspire_right_hand.xml", "inspire-right"),
    "ability": ("robosuite-models", "robosuite_models/assets/grippers/ability_right_hand.xml", "ability-right"),
    "fourier": ("robosuite", "robosuite/models/assets/grippers/fourier_right_hand.xml", None),
    "schunk-svh": ("robosuite-models", "robosuite_models/assets/grippers/schunk_svh_right_hand.xml", None),
}  # fmt: skip


def _err(emb, demo) -> float:
    return float(emb.retarget(demo, hand="right").metadata["hand_metrics"]["fingertip_err_mean_m"])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path)
    args = ap.parse_args()

    import rwsdk
    from rwsdk.embodiments.hand import HandEmbodiment
    from rwsdk.embodiments.model_source import ModelSource, resolve
    from rwsdk.embodiments.package import load_directory
    from rwsdk.errors import MissingDependencyError
    from rwsdk.templates import new_embodiment

    demo = rwsdk.load_demo(SAMPLE, reader="mediapipe")
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for name, (wheel, rel, first) in HANDS.items():
            fmt = "urdf" if rel.endswith(".urdf") else "mjcf"
            try:
                path = Path(resolve(ModelSource(wheel, rel, fmt, (), "", ""))[0])
            except MissingDependencyError as exc:
                print(f"{name}: skipped ({exc})")
                continue
            dirs = [p.parent for p in path.parents if p.name == "robots"][:1]
            dest = new_embodiment(f"bench-{name}", path, tmp, kind="hand", package_dirs=dirs)
            emb = load_directory(next((dest / dest.name.replace("-", "_") / "robots").iterdir()), "right")
            sp, sd = emb.spec, emb.side_spec
            row = {"hand": name, "palm": sd.palm_frame, "scaling": sp.scaling, "proposed_m": _err(emb, demo)}
            flat = dataclasses.replace(sp, scaling=1.0, sides={"right": dataclasses.replace(sd, wrist=np.eye(4))})
            row["identity_m"] = _err(HandEmbodiment(flat, "right"), demo)
            if first is not None:
                from rwsdk_hands import load_embodiment

                tuned = load_embodiment(first)
                if tuned.side_spec.palm_frame == sd.palm_frame:
                    spec = dataclasses.replace(sp, scaling=tuned.spec.scaling,
                                               sides={"right": dataclasses.replace(sd, wrist=tuned.side_spec.wrist)})  # fmt: skip
                    row["hand_tuned_m"] = _err(HandEmbodiment(spec, "right"), demo)
            rows.append(row)
    print(f"{'hand':12s} {'palm':10s} {'scale':>5s} {'proposed':>9s} {'identity':>9s} {'hand-tuned':>10s}  ratios")
    for r in rows:
        tuned = r.get("hand_tuned_m")
        ratio = f"identity/proposed {r['identity_m'] / r['proposed_m']:.1f}x"
        ratio += f", proposed/hand-tuned {r['proposed_m'] / tuned:.2f}" if tuned else ""
        t = f"{1000 * tuned:8.2f}mm" if tuned else "         -"
        print(f"{r['hand']:12s} {r['palm']:10s} {r['scaling']:5.2f} {1000 * r['proposed_m']:7.2f}mm "
              f"{1000 * r['identity_m']:7.2f}mm {t}  {ratio}")  # fmt: skip
    if args.out:
        args.out.write_text(json.dumps(rows, indent=1))


if __name__ == "__main__":
    main()
