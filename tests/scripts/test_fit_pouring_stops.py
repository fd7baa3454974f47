"""``scripts/fit_pouring_stops.py``: the shipped stops reproduce; the teacher uses their fit."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from lfd_envs.domains.pouring.oracle import STOPS_FILE, _Pourer, fit_stop_rule, stop_rule
from tests._scripts import run_script


def test_the_measured_stops_reproduce_and_the_teacher_predicts_with_their_fit(
    tmp_path: Path,
) -> None:
    run_script("fit_pouring_stops.py", "--quick", "--out", str(tmp_path))
    measured = json.loads((tmp_path / "pouring_stops.json").read_text())["stops"]
    shipped = json.loads(STOPS_FILE.read_text())["stops"]
    assert measured == shipped[: len(measured)]  # the simulation is deterministic
    fit = fit_stop_rule(shipped)
    assert stop_rule() == fit and len(shipped) == 20
    assert _Pourer.extra_after_stop(20.0, 50) == pytest.approx(
        20.0 * fit["flow"] + 50 * fit["left"] + fit["constant"]
    )
    # More balls leave after a stop at a higher flow and with a fuller pitcher.
    assert fit["flow"] > 0 and fit["left"] > 0
    with pytest.raises(ValueError, match="at least 3 stops"):
        fit_stop_rule(shipped[:2])
