"""The sphere proxies are cached on disk under a digest of the model, geometry and parameters."""

from __future__ import annotations

import numpy as np

from rwsdk.embodiments.humanoid import spheres as S

from humanoid_helpers import embodiment

FIELDS = ("joint", "center", "radius", "pairs", "group")


def test_cached_sphere_model_equals_a_fresh_one_and_keys_on_the_parameters(tmp_path, monkeypatch) -> None:
    monkeypatch.setattr(S, "cache_dir", lambda: tmp_path)
    emb = embodiment("h1")
    first = S.self_spheres(emb.model, emb.collision_geometry, samples=300)
    assert len(list(tmp_path.glob("spheres-*.npz"))) == 1
    again = S.self_spheres(emb.model, emb.collision_geometry, samples=300)
    fresh = S.self_spheres(emb.model, emb.collision_geometry, samples=300, cache=False)
    for f in FIELDS:
        np.testing.assert_array_equal(getattr(again, f), getattr(first, f))
        np.testing.assert_array_equal(getattr(fresh, f), getattr(first, f))
    assert again.allowance == first.allowance
    S.self_spheres(emb.model, emb.collision_geometry, samples=301)
    assert len(list(tmp_path.glob("spheres-*.npz"))) == 2  # other parameters: another entry
