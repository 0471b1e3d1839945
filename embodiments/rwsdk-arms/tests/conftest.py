"""The ``arm`` fixture: every shipped robot directory's embodiment (model loaded once per session)."""

from __future__ import annotations

import pytest

from rwsdk.embodiments.arm import ArmEmbodiment

from arms_helpers import ROBOTS, embodiment


@pytest.fixture(params=ROBOTS, ids=ROBOTS)
def arm(request: pytest.FixtureRequest) -> ArmEmbodiment:
    return embodiment(request.param)
