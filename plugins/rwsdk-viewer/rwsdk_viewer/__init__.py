"""rwsdk-viewer: an interactive browser viewer (viser) for a demo and its retargeted robots."""

from __future__ import annotations

import logging

logging.getLogger("rwsdk_viewer").addHandler(logging.NullHandler())  # a library: the application picks the handlers

__all__ = ["DemoLayer", "RobotVisual", "Viewer", "open_viewer"]


def __getattr__(name: str):  # keep ``import rwsdk_viewer`` light: viser / pinocchio load on first use
    if name == "Viewer":
        from rwsdk_viewer.app import Viewer

        return Viewer
    if name == "RobotVisual":
        from rwsdk_viewer.robot_visual import RobotVisual

        return RobotVisual
    if name == "DemoLayer":
        from rwsdk_viewer.demo_layer import DemoLayer

        return DemoLayer
    if name == "open_viewer":
        from rwsdk_viewer.loading import open_viewer

        return open_viewer
    raise AttributeError(f"module 'rwsdk_viewer' has no attribute {name!r}")
