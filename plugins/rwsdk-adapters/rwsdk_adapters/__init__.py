"""rwsdk-adapters: readers for the output formats of estimators too heavy to run here.

Hand keypoints from HaMeR / WiLoR dumps, object poses from FoundationPose (``ob_in_cam/*.txt``)
and in BOP format (``scene_gt.json`` + ``scene_camera.json``, or a BOP19 results CSV as MegaPose /
FoundationPose submissions write),
camera trajectories from COLMAP text models and TUM-format trajectories (DROID-SLAM, ORB-SLAM,
evo). Each is an ``rwsdk.readers`` plugin; see docs/readers/adapters.md.
"""

from rwsdk_adapters.bop import BopSceneReader
from rwsdk_adapters.bop_results import BopResultsReader
from rwsdk_adapters.camera import with_camera_trajectory
from rwsdk_adapters.colmap import ColmapReader
from rwsdk_adapters.foundationpose import FoundationPoseReader
from rwsdk_adapters.hamer_wilor import HamerWilorReader
from rwsdk_adapters.tum import TumTrajectoryReader

__all__ = [
    "BopResultsReader",
    "BopSceneReader",
    "ColmapReader",
    "FoundationPoseReader",
    "HamerWilorReader",
    "TumTrajectoryReader",
    "with_camera_trajectory",
]
