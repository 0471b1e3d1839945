"""Repository-wide pytest setup: offscreen MuJoCo rendering.

MuJoCo picks its OpenGL backend from ``MUJOCO_GL`` once, when it is first imported, and any test module
may be the first to import it; so the backend is set here, before collection imports anything. EGL is
what setup.sh installs (libegl1); set MUJOCO_GL=osmesa in the environment to use software rendering.
"""

import os

os.environ.setdefault("MUJOCO_GL", "egl")
