"""The seeded hostile-input corpus (issue 22, tests/fuzz_corpus.py): >= 10 000 cases across the native format,
the readers, robot descriptions and the CLI arguments of retarget / replay / render / run. Every case must be a
typed error or an accepted input (byte flips of a native file must load the saved data); an internal error or a
hang fails the run. The tally is printed with the run."""

from __future__ import annotations

import pytest
from fuzz_corpus import WEIGHTS, run


def test_ten_thousand_hostile_inputs_give_no_internal_error_and_no_hang(capsys, tmp_path) -> None:
    pytest.importorskip("rwsdk_readers")
    tally, seconds = run(cases=sum(WEIGHTS.values()), seed=0, work=tmp_path)
    with capsys.disabled():
        print(f"\n{tally.table()}\n{sum(tally.counts.values())} cases in {seconds:.1f} s")
    assert sum(tally.counts.values()) >= 10_000
    assert set(tally.by_family) == set(WEIGHTS)
    assert tally.counts["internal"] == 0 and tally.counts["hang"] == 0, "\n".join(tally.failures)
    for family, c in tally.by_family.items():  # every family reaches the code: some inputs are refused
        assert c["clean"] > 0, (family, c)
    assert tally.by_family["cli"]["accepted"] > 0  # real retargets ran under hostile options and wrote what they said
