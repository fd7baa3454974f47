"""The teacher of the liquid worlds (``liquid_oracle.py``): its pieces, then three pours.

The drain prediction is checked against advancing the liquid itself through the poses it
describes; the pourer's phases and rates one control period at a time on a reset
environment whose liquid is set by hand (nothing is simulated); three demonstrations
(1D with the teleoperation variability, 2D feasible and infeasible) give the stop rule's
accuracy, the deadline and the variability. The full accuracy report is
``scripts/liquid_oracle_report.py`` (``tests/scripts/test_liquid_oracle_report.py``).
"""

from __future__ import annotations

import copy
from collections.abc import Iterable

import gymnasium as gym
import numpy as np
import pytest

from lfd_envs.domains.pouring import liquid_oracle
from lfd_envs.domains.pouring.liquid import H_MUG, PouringLiquid, edge_pose, flow_start_tilt
from lfd_envs.domains.pouring.liquid_oracle import _LiquidPourer, drain_after_tilt_back
from lfd_envs.domains.pouring.oracle import TeleoperationVariability
from lfd_envs.domains.pouring.scene import MAX_TILT, measured_tilt
from lfd_envs.environment import LfdEnv, unwrap
from lfd_envs.records import Demonstration

DT = 0.004  # (s) the liquid's steps while the fixture pours
PERIOD = 0.04  # (s) the drain's default step: the worlds' control period
MUG_FLOOR = 0.3
EDGE = np.array([0.05, 0.0, MUG_FLOOR + H_MUG + 0.03])  # the pouring edge, just off the brim
FILL = 0.8
POUR_TILT = flow_start_tilt(FILL) + 0.25  # well into the flow


# ===================================================================== the drain
def edge_frame(tilt: float) -> tuple[np.ndarray, np.ndarray]:
    """The rotation and origin of the pitcher turned by ``tilt`` about :data:`EDGE`."""
    rotation, origin, _, _ = edge_pose(tilt, 0.0, EDGE)
    return rotation, origin


@pytest.fixture(scope="module")
def flowing() -> PouringLiquid:
    """80 units poured at 0.5 rad/s from upright to :data:`POUR_TILT`: a steady stream."""
    liquid = PouringLiquid((0.0, 0.0), MUG_FLOOR)
    liquid.reset(100.0 * FILL)
    for angle in np.arange(0.0, POUR_TILT, 0.5 * DT):
        liquid.step(DT, *edge_pose(float(angle), 0.5, EDGE))
    liquid.step(DT, *edge_frame(POUR_TILT))
    assert liquid.stream_on and liquid.flow_rate * liquid.capture > 3.0
    return liquid


def stepped(liquid: PouringLiquid, angles: Iterable[float]) -> float:
    """Units entering the mug while a copy of ``liquid`` advances a period (40 ms) from each
    of ``angles``, the tilts at the periods' middles."""
    ghost = copy.deepcopy(liquid)
    for angle in angles:
        ghost.advance_period(PERIOD, *edge_frame(angle))
    return ghost.in_mug - liquid.in_mug


def tilt_back(start: float, stop: float, rate: float) -> list[float]:
    """The tilts at the middles of the 40-ms periods of a turn back from ``start`` to
    ``stop`` at ``rate`` (rad/s)."""
    n = int(np.ceil((start - stop) / (rate * PERIOD) - 1e-9))
    return [max(start - rate * PERIOD * (k + 0.5), stop) for k in range(n)]


def test_the_drain_is_what_enters_the_mug_while_the_pitcher_tilts_back(
    flowing: PouringLiquid,
) -> None:
    """The drain of a tilt back at 1 rad/s to below the flow-start tilt, then 0.3 s held, is
    what a copy of the liquid pours when advanced through those poses a period at a time
    (0.3 s held: 8 periods), and it leaves the liquid given untouched. A drain that turned
    about another point than the pouring edge, the wrong way, at another rate or step, or
    that advanced the liquid itself fails."""
    stop = flow_start_tilt(FILL) - 0.3
    state = (flowing.left, flowing.in_mug, flowing.spilled, flowing.flow_rate)
    drain = drain_after_tilt_back(flowing, *edge_frame(POUR_TILT), POUR_TILT, stop, 1.0)
    expected = stepped(flowing, tilt_back(POUR_TILT, stop, 1.0) + [stop] * 8)
    assert drain > 0.5  # the stream lasts the ~0.1 s the tilt back takes to stop it
    assert drain == pytest.approx(expected, abs=1e-9)
    fast = drain_after_tilt_back(flowing, *edge_frame(POUR_TILT), POUR_TILT, stop, 2.5)
    expected = stepped(flowing, tilt_back(POUR_TILT, stop, 2.5) + [stop] * 8)
    assert fast == pytest.approx(expected, abs=1e-9)  # the middles at another rate
    assert (flowing.left, flowing.in_mug, flowing.spilled, flowing.flow_rate) == state


def test_a_drain_that_holds_the_tilt_pours_for_the_settling_time(flowing: PouringLiquid) -> None:
    """With ``stop`` at the current tilt nothing turns: the drain is 0.3 s of pouring at that
    tilt in whole 40-ms periods (8), or ``settle`` s when given (0.6 s: 15; 80 ms: 2). A
    drain that stopped while the stream still flows, or held for another time (one period
    more or less), fails."""
    rotation, origin = edge_frame(POUR_TILT)
    drain = drain_after_tilt_back(flowing, rotation, origin, POUR_TILT, POUR_TILT, 1.0)
    assert drain == pytest.approx(stepped(flowing, [POUR_TILT] * 8), abs=1e-9)
    longer = drain_after_tilt_back(flowing, rotation, origin, POUR_TILT, POUR_TILT, 1.0, settle=0.6)
    assert longer == pytest.approx(stepped(flowing, [POUR_TILT] * 15), abs=1e-9)
    assert longer > 1.5 * drain  # (the flow falls as the pitcher empties)
    two_periods = drain_after_tilt_back(
        flowing, rotation, origin, POUR_TILT, POUR_TILT, 1.0, settle=2 * PERIOD
    )
    assert two_periods == pytest.approx(stepped(flowing, [POUR_TILT] * 2), abs=1e-12)


def test_the_drain_starts_from_start_tilt_in_the_measured_frame(flowing: PouringLiquid) -> None:
    """``start_tilt``: the turn back starts there, ``rotation`` being the pose at ``tilt``;
    the same as measuring the pitcher at ``start_tilt``. A higher start drains more. A
    drain that ignored ``start_tilt``, or turned from it relative to the wrong pose, fails."""
    stop = flow_start_tilt(FILL) - 0.3
    higher = POUR_TILT + 0.05
    rotation, origin = edge_frame(POUR_TILT)
    shifted = drain_after_tilt_back(
        flowing, rotation, origin, POUR_TILT, stop, 1.0, start_tilt=higher
    )
    direct = drain_after_tilt_back(flowing, *edge_frame(higher), higher, stop, 1.0)
    assert shifted == pytest.approx(direct, abs=1e-9)
    plain = drain_after_tilt_back(flowing, rotation, origin, POUR_TILT, stop, 1.0)
    assert shifted > plain + 0.05


def test_a_slower_tilt_back_drains_more(flowing: PouringLiquid) -> None:
    """The stream runs longer when the pitcher turns back more slowly: the drain decreases
    with the rate (a rate that were ignored or inverted fails)."""
    stop = flow_start_tilt(FILL) - 0.3
    rotation, origin = edge_frame(POUR_TILT)
    drains = [
        drain_after_tilt_back(flowing, rotation, origin, POUR_TILT, stop, rate)
        for rate in (0.5, 1.0, 2.5)
    ]
    assert drains[0] > drains[1] > drains[2] > 0.0


# ========================================================= the pourer, period by period
@pytest.fixture(scope="module")
def env2d() -> LfdEnv:
    """A 2D liquid world (reset by each test)."""
    return unwrap(gym.make("lfd/PandaPouring2D-v1"))


def pourer_at(
    env: LfdEnv,
    context: list[float],
    speed: float = 1.0,
    tremor: np.ndarray | None = None,
) -> _LiquidPourer:
    """A pourer of a freshly reset episode at ``context``."""
    env.reset(options={"context": context})
    return _LiquidPourer(env.task, speed, tremor)


def set_liquid(
    env: LfdEnv, in_mug: float, flow: float, *, capture: float = 1.0, stream: bool = False
) -> None:
    """The liquid of ``env`` with ``in_mug`` units out of its fill, flowing at ``flow``."""
    liquid = env.task.liquid
    liquid.reset(liquid.initial - in_mug, in_mug)
    liquid.flow_rate, liquid.capture, liquid.stream_on = flow, capture, stream


def test_the_pourer_tilts_fast_then_slowly_before_the_flow_starts(env2d: LfdEnv) -> None:
    """2 rad/s times the speed factor until 0.15 rad before the fill's flow-start tilt, 0.5
    rad/s from there (40 ms periods), commanding its tilt; up to the largest tilt at most;
    the stream starting turns it to pouring. A pourer with other rates, a switch elsewhere,
    a speed not applied, or that ignored the stream fails."""
    speed = 0.8
    pourer = pourer_at(env2d, [FILL, 0.5], speed)
    switch = flow_start_tilt(FILL) - 0.15
    tilts = [pourer.tilt]
    for _ in range(160):
        pourer(env2d)
        assert pourer.phase == "tilt"
        assert pourer.commands[-1][1].tolist() == [pourer.tilt]
        tilts.append(pourer.tilt)
    steps = np.diff(tilts)
    before = np.array(tilts[:-1]) < switch
    assert 10 < before.sum() < 20
    np.testing.assert_allclose(steps[before], 2.0 * speed * 0.04, rtol=1e-12)
    moving = ~before & (np.array(tilts[1:]) < MAX_TILT)
    np.testing.assert_allclose(steps[moving], 0.5 * speed * 0.04, rtol=1e-12)
    assert tilts[-1] == MAX_TILT and pourer.commands[-1][1].tolist() == [MAX_TILT]
    env2d.task.liquid.stream_on = True
    pourer(env2d)
    assert pourer.phase == "pour"
    pourer = pourer_at(env2d, [FILL, 0.5], speed)
    pourer.tilt = switch  # from 0.15 rad before the flow-start tilt on: slowly
    pourer(env2d)
    assert pourer.tilt == pytest.approx(switch + 0.5 * speed * 0.04, abs=1e-12)


@pytest.mark.parametrize(
    ("speed", "in_mug", "desired"),
    [
        (1.0, 15.0, 15.0),  # 10 units to pour: 1.5 units/s per unit
        (0.8, 15.0, 12.0),  # scaled by the speed factor
        (1.0, 24.0, 3.0),  # 1 unit to pour: 1.5 raised to the 3 units/s floor
        (1.0, 0.0, 25.0),  # 25 units to pour: 37.5 lowered to the 25 units/s ceiling
        (1.0, 26.0, 3.0),  # nothing left to pour (not negative)
    ],
)
def test_the_pourer_tilts_further_only_while_the_flow_is_below_the_desired_flow(
    env2d: LfdEnv, speed: float, in_mug: float, desired: float
) -> None:
    """While pouring (target 25 units) the tilt grows by 0.5 rad/s times the speed while the
    outflow is under the desired flow, 1.5 units/s per unit still to pour within [3, 25]
    units/s (times the speed), and holds otherwise, at the desired flow too. A wrong
    gain, bound, speed scaling or comparison fails."""
    for flow, rises in ((0.99 * desired, True), (desired, False), (1.01 * desired, False)):
        pourer = pourer_at(env2d, [FILL, 0.5], speed)
        pourer.phase, pourer.tilt = "pour", 1.2
        set_liquid(env2d, in_mug, flow)
        pourer(env2d)
        assert pourer.phase == "pour"
        assert pourer.tilt == pytest.approx(1.2 + (0.5 * speed * 0.04 if rises else 0.0))


@pytest.mark.parametrize(
    ("in_mug", "flow", "capture", "backs"),
    [
        (24.5, 10.0, 1.0, False),  # 24.5 + 0.4 flowing in the coming period < 25
        (24.5, 15.0, 1.0, True),  # 24.5 + 0.6 >= 25
        (24.5, 15.0, 0.5, False),  # half the stream misses the mug: 24.5 + 0.3
        (25.0, 0.0, 1.0, True),  # the target reached
    ],
)
def test_the_stop_rule_counts_the_mug_and_the_coming_period(
    env2d: LfdEnv, in_mug: float, flow: float, capture: float, backs: bool
) -> None:
    """Upright (nothing would drain) and flowing, the pourer tilts back once the units in
    the mug plus what enters it in the coming 40 ms period reach the target (25 units). A
    rule that forgot the period, the capture, or compared strictly fails."""
    pourer = pourer_at(env2d, [FILL, 0.5])
    pourer.phase, pourer.tilt = "pour", 1.2
    set_liquid(env2d, in_mug, flow, capture=capture, stream=True)
    pourer(env2d)
    assert pourer.phase == ("back" if backs else "pour")


def test_the_stop_rule_waits_for_a_stream_and_a_feasible_target(env2d: LfdEnv) -> None:
    """A full mug stops the pour only while something flows (a stream starting while
    tilting is checked at once), and never when the pitcher holds less than the target
    (20 units for 25: it pours everything); a pitcher holding the target exactly is
    feasible."""
    pourer = pourer_at(env2d, [FILL, 0.5])
    set_liquid(env2d, 25.0, 0.0, stream=False)
    pourer(env2d)
    assert pourer.phase == "tilt"
    env2d.task.liquid.stream_on = True
    pourer(env2d)
    assert pourer.phase == "back"
    pourer = pourer_at(env2d, [0.2, 0.5])
    pourer.phase, pourer.tilt = "pour", 1.5
    set_liquid(env2d, 20.0, 200.0, stream=True)
    pourer(env2d)
    assert pourer.phase == "pour"
    pourer = pourer_at(env2d, [0.5, 1.0])  # 50 units for 50: feasible, just
    pourer.phase, pourer.tilt = "pour", 1.5
    set_liquid(env2d, 50.0, 0.0, stream=True)
    pourer(env2d)
    assert pourer.phase == "back"


def test_the_stop_rule_adds_the_drain_predicted_from_the_intended_tilt(
    env2d: LfdEnv, monkeypatch: pytest.MonkeyPatch
) -> None:
    """The drain is predicted from the pitcher's measured pose (its frame, its measured
    tilt), turning back from the measured tilt minus the last command's tremor (the
    intended tilt) at :attr:`_LiquidPourer.PREDICTED_BACK_RATE` to the stop tilt, and is
    added to the mug and the coming period: 24 + 0.4 + 0.5 < 25 goes on, + 0.7 stops.
    Without a tremor the turn starts at the measured tilt."""
    calls = []
    for extra, phase in ((0.5, "pour"), (0.7, "back")):

        def predicted(*args: object, extra: float = extra, **kwargs: object) -> float:
            calls.append((args, kwargs))
            return extra

        monkeypatch.setattr(liquid_oracle, "drain_after_tilt_back", predicted)
        pourer = pourer_at(env2d, [FILL, 0.5])
        pourer.phase, pourer.tilt, pourer.last_tremor = "pour", 1.2, 0.01
        set_liquid(env2d, 24.0, 10.0, stream=True)
        pourer(env2d)
        assert pourer.phase == phase
    (liquid, rotation, origin, tilt, stop, rate), kwargs = calls[-1]
    frame_origin, frame_rotation = env2d.physics.pitcher_frame()
    assert liquid is env2d.task.liquid
    np.testing.assert_array_equal(rotation, frame_rotation)
    np.testing.assert_array_equal(origin, frame_origin)
    assert tilt == measured_tilt(frame_rotation)
    assert stop == flow_start_tilt(FILL) - 0.3 and rate == _LiquidPourer.PREDICTED_BACK_RATE
    assert kwargs == {"start_tilt": tilt - 0.01}
    pourer = pourer_at(env2d, [FILL, 0.5])  # no tremor yet (none at all in 2D)
    pourer.phase = "pour"
    set_liquid(env2d, 24.0, 10.0, stream=True)
    pourer(env2d)
    assert len(calls) == 3 and calls[-1][1] == {"start_tilt": tilt}


def test_the_tilt_back_goes_at_2_5_rad_s_to_below_the_flow_start_and_holds(
    env2d: LfdEnv,
) -> None:
    """Back at 2.5 rad/s (0.1 rad a period) to 0.3 rad below the fill's flow-start tilt, then
    held there whatever the liquid does. Another rate, end or a pourer that tilts again
    fails."""
    pourer = pourer_at(env2d, [FILL, 0.5])
    stop = flow_start_tilt(FILL) - 0.3
    pourer.phase, pourer.tilt = "back", 2.0
    tilts = []
    while pourer.phase == "back":
        pourer(env2d)
        tilts.append(pourer.tilt)
        assert len(tilts) < 20
    assert tilts == pytest.approx([*np.arange(1.9, stop, -0.1), stop], abs=1e-12)
    set_liquid(env2d, 0.0, 0.0, stream=True)
    for _ in range(3):
        pourer(env2d)
        assert pourer.phase == "hold" and pourer.tilt == stop
        assert pourer.commands[-1][1].tolist() == [stop]
    # landing within its 1e-9 rad rounding tolerance above the stop tilt is arriving
    pourer.phase, pourer.tilt = "back", (stop + 1e-9) + 0.1
    pourer(env2d)
    assert pourer.tilt == stop + 1e-9 and pourer.phase == "hold"


@pytest.mark.parametrize(("time", "phase"), [(5.66, "tilt"), (5.7, "back")])
def test_nothing_is_poured_after_5_7_s(env2d: LfdEnv, time: float, phase: str) -> None:
    """At 5.7 s a pourer still tilting or pouring tilts back (not at 5.66 s)."""
    for current in ("tilt", "pour"):
        pourer = pourer_at(env2d, [FILL, 0.5])
        pourer.phase, pourer.tilt = current, 1.5
        env2d.physics.data.time = time
        pourer(env2d)
        assert pourer.phase == (current if phase == "tilt" else "back")
        assert (pourer.tilt < 1.5) == (phase == "back")


def test_the_tremor_is_added_to_the_commanded_tilt_within_its_range(env2d: LfdEnv) -> None:
    """Period k commands the tilt plus tremor k (the last one once the series ends), clipped
    to [0, the largest tilt]; the tilt itself has no tremor and is clipped alike."""
    tremor = np.array([-0.02, 0.01, 0.03])
    pourer = pourer_at(env2d, [FILL, 0.5], tremor=tremor)
    commanded = []
    for _ in range(5):
        pourer(env2d)
        commanded.append(pourer.commands[-1][1][0])
    expected = 0.08 * np.arange(1, 6) + np.array([-0.02, 0.01, 0.03, 0.03, 0.03])
    np.testing.assert_allclose(commanded, expected, atol=1e-12)
    assert pourer.tilt == pytest.approx(0.4)
    pourer.tilt, pourer.tremor = 0.0, np.array([-0.02])
    pourer.phase = "hold"
    pourer(env2d)
    assert pourer.commands[-1][1][0] == 0.0
    pourer.tilt, pourer.tremor = MAX_TILT, np.array([0.02])
    pourer(env2d)
    assert pourer.commands[-1][1][0] == MAX_TILT
    pourer.tilt, pourer.tremor = -0.05, None  # the tilt itself is kept within range too
    pourer(env2d)
    assert pourer.tilt == 0.0 and pourer.commands[-1][1][0] == 0.0


def test_the_3d_pourer_first_carries_the_pitcher_without_tilting() -> None:
    """3D: for 1.5 s the pourer only approaches the pouring pose (no tilt), then tilts."""
    env = unwrap(gym.make("lfd/PandaPouring3D-v1"))
    env.reset(options={"context": [FILL, 0.5, 0.5]})
    pourer = _LiquidPourer(env.task, 1.0, None)
    pourer(env)
    assert pourer.phase == "approach" and pourer.tilt == 0.0
    assert [t for t, _ in pourer.commands] == [0.0, 0.04]  # the period's time stamps
    env.physics.data.time = 1.46  # the last approach period
    pourer(env)
    assert pourer.phase == "tilt" and pourer.tilt == 0.0
    pourer(env)
    assert pourer.tilt == pytest.approx(0.08)


# ======================================================== three demonstrations
# (each test makes its own: a test that reused another's would not be credited with the
# teacher's code it exercises, as mutmut attributes the calls of a shared fixture to the
# first test using it)
def demonstrate(dims: int, context: list[float], seed: int) -> Demonstration:
    """The teacher's demonstration at ``context`` in the ``dims``-D liquid world."""
    env = gym.make(f"lfd/PandaPouring{dims}D-v1")
    return unwrap(env).oracle.demonstrate(context, np.random.default_rng(seed))


def test_a_1d_demonstration_pours_a_full_mug_with_the_seeded_variability() -> None:
    """1D (fill 0.8 for a full mug): within 0.5 unit of the 50 units (the report's
    accuracy: a stop rule that ignored the drain after the tilt back, or what flows in the
    coming period, overshoots). The speed factor is the seed's first uniform draw in
    [0.8, 1.2] (it scales the fast tilt), and the commanded tilt is the pourer's plus the
    seed's tremor series (drawn next, at the control times): held at the stop tilt, 0.3
    rad below the flow-start tilt, the command is that tilt plus the tremor."""
    seed = 7
    env = gym.make("lfd/PandaPouring1D-v1")
    oracle = unwrap(env).oracle
    demo = oracle.demonstrate([FILL], np.random.default_rng(seed))
    info = demo.info
    assert info["target"] == 50.0 and info["shortfall"] == 0.0
    assert abs(info["liquid_in_mug"] - 50.0) <= 0.5
    assert demo.task_cost == pytest.approx(abs(info["liquid_in_mug"] - 50.0))
    assert info["liquid_left"] > 20.0  # it stopped: a good part is still in the pitcher
    rng = np.random.default_rng(seed)
    speed = rng.uniform(0.8, 1.2)
    tremor = TeleoperationVariability().tremor_series(rng, oracle._control_times())
    assert info["oracle_speed"] == speed
    commanded = demo.commanded.values[1:, 0]  # period k's command (after the start value)
    steady = commanded - tremor[: len(commanded)]
    np.testing.assert_allclose(steady[-20:], flow_start_tilt(FILL) - 0.3, atol=1e-12)
    np.testing.assert_allclose(np.diff(steady[:8]), 2.0 * speed * 0.04, atol=1e-12)


def test_a_2d_demonstration_pours_its_target_without_variability() -> None:
    """2D (25 units out of 80): within 0.5 unit of the target, at speed 1 and without
    tremor: the tilt held exactly 0.3 rad below the flow-start tilt at the end."""
    demo = demonstrate(2, [FILL, 0.5], 0)
    info = demo.info
    assert info["target"] == 25.0 and info["shortfall"] == 0.0
    assert abs(info["liquid_in_mug"] - 25.0) <= 0.5
    assert info["liquid_left"] > 20.0
    assert info["oracle_speed"] == 1.0
    np.testing.assert_array_equal(demo.commanded.values[-20:, 0], flow_start_tilt(FILL) - 0.3)


def test_an_infeasible_pour_empties_the_pitcher_then_tilts_back_at_the_deadline() -> None:
    """30 units for a target of 45: everything is poured (the pitcher tilted to its largest
    tilt), until 5.7 s; then back at 2.5 rad/s to 0.3 rad below the flow-start tilt."""
    demo = demonstrate(2, [0.3, 0.9], 0)
    info = demo.info
    assert info["shortfall"] == pytest.approx(15.0)
    assert info["liquid_left"] < 1e-6
    assert info["liquid_in_mug"] + info["liquid_spilled"] == pytest.approx(30.0)
    time, tilt = demo.commanded.time, demo.commanded.values[:, 0]
    assert tilt[time <= 5.72].max() == MAX_TILT and tilt[np.isclose(time, 5.72)] == MAX_TILT
    after = time > 5.72
    stop = flow_start_tilt(0.3) - 0.3
    np.testing.assert_allclose(np.diff(tilt[after])[:3], -0.1, atol=1e-9)
    assert tilt[-1] == pytest.approx(stop) and np.all(np.diff(tilt[after]) <= 0.0)
