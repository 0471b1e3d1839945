"""rwsdk exporters (npz, robomimic-style HDF5, LeRobot v3) and the batch pipeline behind ``rwsdk run``."""

from rwsdk_export.episode import Episode, episode_arrays

__all__ = ["Episode", "episode_arrays"]
