"""rwsdk-mediapipe: hand keypoints from video with MediaPipe, run in an isolated environment.

::

    from rwsdk_mediapipe import estimate_video
    demo = estimate_video("hand.mp4", out="demo.npz")   # builds the environment on first use

See docs/estimators/video_hands.md.
"""

from rwsdk_mediapipe.estimator import MediaPipeHands, estimate_video
from rwsdk_mediapipe.isolated_env import IsolatedEnvironment, default_cache_dir, ensure_environment
from rwsdk_mediapipe.pins import PINS

__all__ = ["PINS", "IsolatedEnvironment", "MediaPipeHands", "default_cache_dir", "ensure_environment", "estimate_video"]
