"""The ``object_swap`` augmenter: the held object replaced by its K most similar library meshes.

Each substitute is aligned to the source by principal axes and scaled per axis to the source's AABB
(:func:`rwsdk_augment.shape_match.bind_to_source`), so the source's poses and the hand trajectory replay on it
unchanged. Outputs are kept only when the replay check (:func:`rwsdk_augment.check.keep_replayable`) passes.
"""

from __future__ import annotations

import dataclasses
from typing import Any

from rwsdk.core.demo import HOIDemo
from rwsdk.errors import ValidationError
from rwsdk_augment.check import AugmentationRejected
from rwsdk_augment.holds import Holds, find_holds
from rwsdk_augment.mesh_library import LibraryEntry, load_library
from rwsdk_augment.shape_match import Similarity, bind_to_source, canonical_points, similarity


def rank_library(
    mesh: Any,
    tags: tuple[str, ...],
    library: list[LibraryEntry],
    weights: tuple[float, float, float] = (1.0, 0.5, 0.2),
    seed: int = 0,
) -> list[tuple[LibraryEntry, Similarity]]:
    """(entry, similarity) of every library entry to ``mesh`` / ``tags``, most similar (lowest S) first."""
    if not library:
        raise ValidationError("object_swap.library", "at least one mesh entry", "an empty library")
    a, b, c = weights
    pa = canonical_points(mesh, seed=seed)
    scored = [(e, similarity(pa, tags, canonical_points(e.mesh, seed=seed), e.tags, a, b, c)) for e in library]
    return sorted(scored, key=lambda es: (es[1].S, es[0].name))


def _swapped(demo: Any, name: str | None, augmenter: str) -> tuple[HOIDemo, int, Holds | None]:
    """(canonical demo, index of the object to swap, the holds when they chose it).

    ``name`` None: the held object, the one the grasp segments name (:func:`rwsdk_augment.holds.find_holds`)."""
    from rwsdk.actions import CanonicalActions

    base = demo.demo if isinstance(demo, CanonicalActions) else demo
    if not isinstance(base, HOIDemo):
        raise ValidationError(f"{augmenter}(demo)", "an rwsdk.HOIDemo or rwsdk.CanonicalActions", type(demo).__name__)
    if base.frame != "canonical":
        raise ValidationError(f"{augmenter}.demo.frame", "'canonical'", repr(base.frame))
    if not base.objects:
        raise AugmentationRejected(augmenter, "the demo has no object track")
    holds = None
    if name is None:
        holds = find_holds(demo, augmenter)
        name = holds.object
    for i, o in enumerate(base.objects):
        if o.name == name:
            return base, i, holds
    raise ValidationError(f"{augmenter}.object", f"one of {[o.name for o in base.objects]}", repr(name))


class ObjectSwap:
    """``augment(demo, k=3, library=None, weights=(1, 0.5, 0.2), object=None, embodiment="panda", replay_check=True)``.

    ``demo``: a canonical :class:`rwsdk.HOIDemo` or :class:`rwsdk.CanonicalActions`. Returns ``[demo']`` (at most
    ``k``): the demo with the object (``object`` None: the held one, named by the grasp segments of the canonical
    actions, :mod:`rwsdk_augment.holds`; those segments become the output's where the demo had none) carrying a
    substitute mesh (an embedded ``trimesh.Trimesh`` in the source object's frame, ``scale`` 1) and the
    substitute's tags; ``provenance["augmentation"]`` records the source, substitute, rank, S and its terms.
    ``library`` defaults to :func:`rwsdk_augment.mesh_library.load_library()`. With ``replay_check``, only the
    substitutes whose retargeted trajectory replays successfully on ``embodiment`` are returned.

    Raises:
        AugmentationRejected: no object held (``object`` None), or the object to swap has no mesh.
        ValidationError: demo not canonical, no such object, empty library, bad k.
    """

    name = "object_swap"

    def augment(
        self,
        demo: Any,
        k: int = 3,
        library: list[LibraryEntry] | None = None,
        weights: tuple[float, float, float] = (1.0, 0.5, 0.2),
        object: str | None = None,
        embodiment: str = "panda",
        replay_check: bool = True,
        seed: int = 0,
        **options: Any,
    ) -> list[HOIDemo]:
        if options:
            raise ValidationError(
                "object_swap.options", "k, library, weights, object, embodiment, replay_check, seed", str(sorted(options))
            )
        if not isinstance(k, int) or k < 1:
            raise ValidationError("object_swap.k", "an integer >= 1", repr(k))
        demo, i, holds = _swapped(demo, object, self.name)
        src = demo.objects[i]
        if src.mesh is None:
            raise AugmentationRejected(
                self.name, f"objects[{src.name}].mesh is None: no shape to match substitutes to (held object {src.name!r})"
            )
        src_mesh = src.load_mesh()
        lib = load_library() if library is None else list(library)
        ranked = rank_library(src_mesh, src.tags, lib, weights, seed)[:k]
        out = []
        for rank, (entry, sim) in enumerate(ranked):
            mesh = bind_to_source(entry.mesh, src_mesh, seed=seed)
            obj = dataclasses.replace(src, mesh=mesh, scale=1.0, tags=entry.tags, uid=entry.name)
            prov = dict(demo.provenance)
            record = {
                "name": self.name, "object": src.name, "source_tags": list(src.tags), "substitute": entry.name,
                "substitute_source": entry.source, "rank": rank, "S": sim.S, "chamfer": sim.chamfer,
                "iou_aabb": sim.iou, "jaccard": sim.jaccard, "weights": list(weights), **(holds.record() if holds else {}),
            }  # fmt: skip
            prov["augmentation"] = [*prov.get("augmentation", []), record]
            objects = tuple(obj if j == i else o for j, o in enumerate(demo.objects))
            swapped = demo.replace(objects=objects, provenance=prov)
            out.append(holds.labelled_demo(swapped) if holds else swapped)
        if not replay_check:
            return out
        from rwsdk_augment.check import keep_replayable

        return [d for d, _, _ in keep_replayable(out, embodiment)]
