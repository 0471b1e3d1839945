"""Sequence inverse kinematics behind one signature: a fast built-in solver and pink, mink, placo backends.

from rwsdk.ik import IKOptions, solve_sequence
result = solve_sequence(model, targets, backend="builtin", options=IKOptions(dt=1 / 30))
result.check()   # residuals re-computed with Pinocchio FK
"""

from rwsdk.ik.backends import BackendInfo, BackendOutput, available_backends
from rwsdk.ik.options import IKOptions, IKResult
from rwsdk.ik.solve import solve_pose, solve_sequence

__all__ = ["BackendInfo", "BackendOutput", "IKOptions", "IKResult", "available_backends", "solve_pose", "solve_sequence"]
