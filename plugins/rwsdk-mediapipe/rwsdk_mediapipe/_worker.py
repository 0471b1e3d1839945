"""Worker run inside the isolated MediaPipe environment (never imports rwsdk).

Usage: ``python -I _worker.py VIDEO OUT.npz PARAMS_JSON [VIDEO OUT.npz]...``: extra pairs are more videos of
a batch, processed in order in the same process, each with a fresh ``Hands`` instance (no tracking state
carried from one video to the next).

Protocol (version 1), one JSON object per line on stdout:

- ``{"event": "start", "index": i}`` before the i-th video of the command line (0 for the first).

- ``{"event": "opened", "frames": N, "fps": f, "width": w, "height": h}``: N is the container's
  frame count (may be approximate; only used for the progress bar).
- ``{"event": "progress", "done": i}`` every ``progress_every`` frames.
- ``{"event": "finished", "frames": n}`` after OUT.npz is written (n frames decoded).
- ``{"event": "error", "code": c, "detail": d}`` with ``c`` one of ``not_a_video``,
  ``no_frames``, then exit status 3. Other failures exit non-zero with a traceback on stderr.

OUT.npz holds, for T decoded frames and M = ``max_num_hands`` slots per frame (NaN / -1 where a
slot is empty): ``image_landmarks`` (T, M, 21, 3) normalised x, y in [0, 1] of width / height and
MediaPipe's relative z; ``world_landmarks`` (T, M, 21, 3) [m], MediaPipe's metric hand-centred
coordinates; ``label`` (T, M) int8 (0 = MediaPipe "Left", 1 = "Right", -1 = empty); ``score``
(T, M) float32 handedness score; ``pos_msec`` (T,) decoder timestamps [ms]; scalars ``fps``,
``width``, ``height`` (of the decoded frames), ``header_frames``, ``mediapipe_version``.
"""

import json
import sys

import cv2
import mediapipe
import numpy as np


def emit(**event):
    sys.stdout.write(json.dumps(event) + "\n")
    sys.stdout.flush()


def fail(code, detail):
    emit(event="error", code=code, detail=detail)
    sys.exit(3)


def main(video, out, params):
    cap = cv2.VideoCapture(video)
    if not cap.isOpened():
        fail("not_a_video", "OpenCV (FFmpeg backend) cannot open it as a video")
    fps = float(cap.get(cv2.CAP_PROP_FPS) or 0.0)
    width = int(cap.get(cv2.CAP_PROP_FRAME_WIDTH) or 0)
    height = int(cap.get(cv2.CAP_PROP_FRAME_HEIGHT) or 0)
    header_frames = int(cap.get(cv2.CAP_PROP_FRAME_COUNT) or 0)
    max_frames = params.get("max_frames")
    m = int(params["max_num_hands"])
    emit(event="opened", frames=min(header_frames, max_frames or header_frames), fps=fps, width=width, height=height)
    hands = mediapipe.solutions.hands.Hands(
        static_image_mode=bool(params["static_image_mode"]),
        max_num_hands=m,
        model_complexity=int(params["model_complexity"]),
        min_detection_confidence=float(params["min_detection_confidence"]),
        min_tracking_confidence=float(params["min_tracking_confidence"]),
    )
    image_lm, world_lm, labels, scores, msec = [], [], [], [], []
    every = int(params.get("progress_every", 10))
    while max_frames is None or len(msec) < max_frames:
        ok, bgr = cap.read()
        if not ok:
            break
        if not msec:  # the decoded size (OpenCV applies rotation metadata, so the header's may be swapped)
            height, width = bgr.shape[:2]
        msec.append(float(cap.get(cv2.CAP_PROP_POS_MSEC)))
        res = hands.process(cv2.cvtColor(bgr, cv2.COLOR_BGR2RGB))
        il = np.full((m, 21, 3), np.nan, np.float32)
        wl = np.full((m, 21, 3), np.nan, np.float32)
        lab = np.full(m, -1, np.int8)
        sc = np.full(m, np.nan, np.float32)
        found = res.multi_hand_landmarks or []
        for k in range(min(len(found), m)):
            il[k] = [(p.x, p.y, p.z) for p in found[k].landmark]
            wl[k] = [(p.x, p.y, p.z) for p in res.multi_hand_world_landmarks[k].landmark]
            cls = res.multi_handedness[k].classification[0]
            lab[k] = 0 if cls.label == "Left" else 1
            sc[k] = cls.score
        image_lm.append(il)
        world_lm.append(wl)
        labels.append(lab)
        scores.append(sc)
        if len(msec) % every == 0:
            emit(event="progress", done=len(msec))
    cap.release()
    hands.close()
    if not msec:
        fail("no_frames", "the container opened but no frame could be decoded")
    np.savez(
        out,
        image_landmarks=np.stack(image_lm),
        world_landmarks=np.stack(world_lm),
        label=np.stack(labels),
        score=np.stack(scores),
        pos_msec=np.asarray(msec),
        fps=np.float64(fps),
        width=np.int64(width),
        height=np.int64(height),
        header_frames=np.int64(header_frames),
        mediapipe_version=np.str_(mediapipe.__version__),
    )
    emit(event="finished", frames=len(msec))


if __name__ == "__main__":
    params = json.loads(sys.argv[3])
    pairs = [(sys.argv[1], sys.argv[2])] + list(zip(sys.argv[4::2], sys.argv[5::2]))
    for index, (video, out) in enumerate(pairs):
        emit(event="start", index=index)
        main(video, out, params)
