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

``--fit`` adds a lower bound for the calibration: the wrist placement (3 translations [m] and a rotation vector
[rad], both in the palm frame, applied to the proposal's) is fitted directly to the 621 frames at the proposed
scale (scipy Powell, ``--fit-evals`` retargets per hand, from the proposal), with the same fingertip points and
retargeting; it reports the best mean fingertip error found, the fitted offsets and the per-finger mean errors of
the proposal and of the fit (which fingers cannot follow whatever the placement). ``--fit-scale`` frees the scale
too; the error is measured on the scaled human, so a smaller scale shrinks it without following any better: that
fit minimises, and reports, the error at the proposed scale's units (error x proposed / fitted scale). Fitted on
the frames it is measured on, it bounds what any placement rule could reach on this recording; ``--fit-holdout``
also fits on each half of the recording and measures on the other, to tell a placement the rule misses (it
holds out) from one fitted to this recording's noise (it does not).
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


def _placed(emb, p):
    """``emb``'s spec with the wrist moved by ``p`` (7,): xyz [m] and rotation vector [rad] in the palm frame, log scale."""
    from scipy.spatial.transform import Rotation

    from rwsdk.embodiments.hand import HandEmbodiment

    sp, sd = emb.spec, emb.side_spec
    w = np.array(sd.wrist, float)
    w[:3, 3] += p[:3]
    w[:3, :3] = Rotation.from_rotvec(p[3:6]).as_matrix() @ w[:3, :3]
    spec = dataclasses.replace(sp, scaling=float(sp.scaling * np.exp(p[6])), sides={"right": dataclasses.replace(sd, wrist=w)})
    return HandEmbodiment(spec, "right")


def _finger_errors(emb, demo) -> dict[str, float]:
    """Mean fingertip error [m] per finger over the valid frames (the retargeting of ``emb.retarget``, no contact)."""
    from rwsdk.embodiments.hand.hand_metrics import tip_errors
    from rwsdk.embodiments.hand.wrist import in_wrist_frame, wrist_frames

    track = next(h for h in demo.hands if h.side == "right")
    kp = np.where(track.complete[:, None, None], track.keypoints, np.nan)
    frames = wrist_frames(kp, "right")
    valid = track.complete & np.isfinite(frames).all(axis=(1, 2))
    res = emb.solve_keypoints(in_wrist_frame(kp, frames), valid)
    e = tip_errors(res.tips, res.tip_targets)[valid].mean(axis=0)
    return {emb.side_spec.points[i].finger: float(v) for i, v in zip(emb.tip_indices, e, strict=True)}


def _half(demo, first: bool):
    """The first or second half of ``demo``'s frames (its right-hand track; the bundled recording has no objects)."""
    n, h = demo.num_frames, demo.hand("right")
    sl = slice(0, n // 2) if first else slice(n // 2, n)
    cut = {f.name: getattr(h, f.name) for f in dataclasses.fields(h)}
    cut = {k: v[sl] if isinstance(v, np.ndarray) and v.ndim and len(v) == n else v for k, v in cut.items()}
    return demo.replace(timestamps=demo.timestamps[sl], hands=(type(h)(**cut),))


def _holdout(emb, demo, evals: int) -> list[dict]:
    """Placement fitted (at the proposed scale) on each half of ``demo``, measured on the other half [m]."""
    from scipy.optimize import minimize

    out = []
    for first in (True, False):
        train, test = _half(demo, first), _half(demo, not first)
        res = minimize(lambda x, d=train: _err(_placed(emb, np.r_[x, 0.0]), d), np.zeros(6), method="Powell",
                       options={"xtol": 1e-3, "ftol": 1e-5, "maxfev": evals})  # fmt: skip
        fitted = _placed(emb, np.r_[res.x, 0.0])
        out.append({"train": "first half" if first else "second half", "train_proposed_m": _err(emb, train),
                    "train_fit_m": float(res.fun), "test_proposed_m": _err(emb, test),
                    "test_fit_m": _err(fitted, test)})  # fmt: skip
    return out


def _fit(emb, demo, evals: int, scale: bool) -> dict:
    """The fitted lower bound of ``emb``'s placement, with the scale fixed or free (see the module docstring)."""
    from scipy.optimize import minimize

    n = 7 if scale else 6
    res = minimize(lambda x: _err(_placed(emb, np.r_[x, np.zeros(7 - n)]), demo) / np.exp(x[6] if scale else 0.0),
                   np.zeros(n), method="Powell", options={"xtol": 1e-3, "ftol": 1e-5, "maxfev": evals})  # fmt: skip
    res.x = np.r_[res.x, np.zeros(7 - n)]
    best = _placed(emb, res.x)
    return {
        "fit_m": float(res.fun),
        "fit_evals": int(res.nfev),
        "fit_dxyz_m": [float(v) for v in res.x[:3]],
        "fit_rot_deg": float(np.degrees(np.linalg.norm(res.x[3:6]))),
        "fit_rotvec_rad": [float(v) for v in res.x[3:6]],
        "fit_scaling": float(best.spec.scaling),
        "fingers_proposed_m": _finger_errors(emb, demo),
        "fingers_fit_m": _finger_errors(best, demo),
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path)
    ap.add_argument("--fit", action="store_true", help="also fit wrist placement and scale to the frames (lower bound)")
    ap.add_argument("--fit-scale", action="store_true", help="--fit frees the scale too (error in proposed-scale units)")
    ap.add_argument("--fit-holdout", action="store_true", help="--fit also on each half, measured on the other")
    ap.add_argument("--fit-evals", type=int, default=400, help="retargets per hand for --fit")
    ap.add_argument("--hands", nargs="+", choices=list(HANDS), default=list(HANDS))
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
        for name in args.hands:
            wheel, rel, first = HANDS[name]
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
            if args.fit:
                row |= _fit(emb, demo, args.fit_evals, args.fit_scale)
                if args.fit_holdout:
                    row["holdout"] = _holdout(emb, demo, args.fit_evals)
            rows.append(row)
    print(f"{'hand':12s} {'palm':10s} {'scale':>5s} {'proposed':>9s} {'identity':>9s} {'hand-tuned':>10s}  ratios")
    for r in rows:
        tuned = r.get("hand_tuned_m")
        ratio = f"identity/proposed {r['identity_m'] / r['proposed_m']:.1f}x"
        ratio += f", proposed/hand-tuned {r['proposed_m'] / tuned:.2f}" if tuned else ""
        t = f"{1000 * tuned:8.2f}mm" if tuned else "         -"
        print(f"{r['hand']:12s} {r['palm']:10s} {r['scaling']:5.2f} {1000 * r['proposed_m']:7.2f}mm "
              f"{1000 * r['identity_m']:7.2f}mm {t}  {ratio}")  # fmt: skip
    if args.fit:
        what = "wrist xyz + rotation + scale" if args.fit_scale else "wrist xyz + rotation at the proposed scale"
        print(f"\nfitted lower bound ({what}, fitted to the frames); per-finger mean error, mm")
        for r in rows:
            d = ", ".join(f"{1000 * v:+.0f}" for v in r["fit_dxyz_m"])
            print(f"{r['hand']:12s} proposed {1000 * r['proposed_m']:6.2f}mm  fit {1000 * r['fit_m']:6.2f}mm "
                  f"({r['fit_m'] / r['proposed_m']:.2f}x; {r['fit_evals']} evals): wrist {d} mm, "
                  f"{r['fit_rot_deg']:.1f} deg, scale {r['fit_scaling']:.3f}")  # fmt: skip
            for k in ("proposed", "fit"):
                f = r[f"fingers_{k}_m"]
                print(f"{'':12s} {k:8s} " + "  ".join(f"{n} {1000 * v:5.1f}" for n, v in f.items()))
            for h in r.get("holdout", []):
                print(f"{'':12s} fitted on the {h['train']}: {1000 * h['train_proposed_m']:.2f} -> "
                      f"{1000 * h['train_fit_m']:.2f}mm; on the other half (held out) {1000 * h['test_proposed_m']:.2f} -> "
                      f"{1000 * h['test_fit_m']:.2f}mm")  # fmt: skip
    if args.out:
        args.out.write_text(json.dumps(rows, indent=1))


if __name__ == "__main__":
    main()
