"""The toolkit generic embodiments are built from, so a robot can be data instead of code.

- :mod:`rwsdk.embodiments.toml_table`: typed access to spec tables, errors naming file and key.
- :mod:`rwsdk.embodiments.model_source`: a model file inside the installed wheel that ships it.
- :mod:`rwsdk.embodiments.urdf_patch`: renamed copies of URDFs whose link and joint names clash.
- :mod:`rwsdk.embodiments.arm`: the generic arm + parallel gripper embodiment, built from a
  ``spec.toml`` (first-party arms in ``rwsdk-arms`` and ``rwsdk new embodiment`` plugins use it).

Nothing here imports Pinocchio or MuJoCo at import time.
"""
