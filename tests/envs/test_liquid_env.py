"""The liquid pouring worlds (``lfd/PandaPouring{1,2,3}D-v1``) and their teacher.

The liquid model itself is tested in ``test_liquid.py``; these tests check it inside the
environments: determinism, conservation through every physics step, the pitcher's motion
sensors it advances from once per period, a stream that misses the
mug, and the teacher's accuracy and smoothness (``scripts/liquid_oracle_report.py``).
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

from lfd_envs import execute
from lfd_envs.records import Trajectory

TIME = np.linspace(0.0, 6.0, 100)
TILT = np.interp(TIME, [0.0, 1.5, 3.5, 4.5, 6.0], [0.0, 1.9, 2.2, 1.0, 0.5])


def test_a_movement_repeats_bit_for_bit() -> None:
    env = gym.make("lfd/PandaPouring2D-v1")
    movement = Trajectory(TIME, TILT, ("tilt",))
    first = execute(env, movement, context=[0.8, 0.5], seed=0)
    second = execute(env, movement, context=[0.8, 0.5], seed=3)
    np.testing.assert_array_equal(first.trajectory.values, second.trajectory.values)
    assert first.task_cost == second.task_cost and first.info == second.info
    assert first.info["liquid_in_mug"] > 10  # the movement pours


def test_the_liquid_advances_once_per_period_from_its_middle() -> None:
    """The env advances the liquid once per control period, by the period's length (no
    per-step hook: the steps run in ``mj_step(n)`` calls), and the liquid is conserved
    after every period: a period missing, repeated, of the wrong length, or a leak fail."""
    from lfd_envs.domains.pouring.liquid_task import LiquidPouringTask
    from lfd_envs.task import Task

    assert LiquidPouringTask.after_substep is Task.after_substep
    env = gym.make("lfd/PandaPouring1D-v1")
    task = env.unwrapped.task
    liquid = task.liquid
    advance, durations, gaps = liquid.advance_period, [], []

    def checked(duration, *pose):
        poured = advance(duration, *pose)
        durations.append(duration)
        gaps.append(abs(liquid.left + liquid.in_mug + liquid.spilled - liquid.initial))
        return poured

    liquid.advance_period = checked
    rollout = execute(env, Trajectory(TIME, TILT, ("tilt",)), context=[1.0], seed=0)
    assert len(durations) == round(7.0 / task.control_dt)  # every period
    np.testing.assert_allclose(durations, task.control_dt, rtol=1e-12)
    assert max(gaps) <= 1e-9
    assert rollout.info["liquid_in_mug"] > 10


def test_the_motion_sensors_hold_what_the_liquid_read_after_every_physics_step() -> None:
    """The period's rows of the pitcher's motion sensors are, step by step, ``data.xmat``,
    ``data.xpos`` and ``mj_objectVelocity(XBODY, world)`` read after each physics step
    (the pre-integration kinematics of that step), at the step's start time; and the liquid
    advances by one period from the middle row (the state at ``t0 + period / 2``) bit for
    bit, while it pours. A centre-of-mass or local-frame velocity, a transposed rotation,
    rows out of order or shifted by a step, another row fail."""
    import copy

    import mujoco

    from lfd_envs.control.tracking import track

    env = gym.make("lfd/PandaPouring2D-v1")
    base = env.unwrapped
    env.reset(options={"context": [0.8, 0.5]})
    for _ in range(40):  # tilt toward the largest tilt until the liquid flows
        env.step(np.array([1.0]))
    task, physics = base.task, base.physics
    model, data, body = physics.model, physics.data, physics.pitcher_body
    per_step = []

    def read(p) -> None:
        velocity = np.zeros(6)
        mujoco.mj_objectVelocity(model, data, mujoco.mjtObj.mjOBJ_XBODY, body, velocity, 0)
        per_step.append(
            (p.time - p.timestep, data.xmat[body].reshape(3, 3).copy(),
             data.xpos[body].copy(), velocity[3:], velocity[:3])
        )  # fmt: skip

    n = base.n_substeps
    reference = task.segment_reference(physics, [1.9], [2.0], physics.time, physics.time + 0.04)
    twin = copy.deepcopy(task.liquid)
    track(physics, reference, n, settings=task.controller_settings(), on_substep=read)
    times, rotations, origins, velocities, omegas = physics.pitcher_motion_history()
    assert len(per_step) == n == len(times)
    np.testing.assert_allclose(times, [row[0] for row in per_step], rtol=0, atol=1e-12)
    np.testing.assert_array_equal(rotations, [row[1] for row in per_step])
    np.testing.assert_array_equal(origins, [row[2] for row in per_step])
    np.testing.assert_allclose(velocities, [row[3] for row in per_step], rtol=0, atol=1e-12)
    np.testing.assert_allclose(omegas, [row[4] for row in per_step], rtol=0, atol=1e-12)
    start, rotation, origin, velocity, omega = per_step[n // 2]
    assert start == pytest.approx(times[0] + n * physics.timestep / 2, abs=1e-12)
    twin.advance_period(n * physics.timestep, rotation, origin, velocity, omega)
    task.after_period(physics)
    liquid = task.liquid
    assert liquid.stream_on and liquid.flow_rate > 1.0  # it pours
    assert (liquid.left, liquid.in_mug, liquid.spilled, liquid.flow_rate) == (
        twin.left, twin.in_mug, twin.spilled, twin.flow_rate
    )  # fmt: skip
    assert (liquid.jet_origin, liquid.landing_point) == (twin.jet_origin, twin.landing_point)


def test_a_pitcher_held_away_from_the_mug_spills_everything() -> None:
    env = gym.make("lfd/PandaPouring3D-v1")
    task = env.unwrapped.task
    env.reset(options={"context": [0.8, 0.5, 0.5]})
    start = task.start_movement()
    away = start + np.array([0.25, 0.0, 0.0, 0.0, 0.0, 0.0])  # 25 cm beyond the mug
    poured = away + np.array([0.0, 0.0, 0.0, 0.0, -2.4, 0.0])
    values = np.array([start, away, poured, poured])
    movement = Trajectory(np.array([0.0, 1.5, 3.5, 6.0]), values, task.movement_columns)
    rollout = execute(env, movement, context=[0.8, 0.5, 0.5], seed=0)
    info = rollout.info
    assert info["liquid_in_mug"] == 0.0
    assert info["liquid_spilled"] > 0.9 * (info["liquid_initial"] - info["liquid_left"]) > 20
    assert rollout.task_cost == pytest.approx(50 * 0.5)


@pytest.mark.parametrize("version", [0, 1])
def test_recorded_pitcher_angles_stay_continuous_past_a_quarter_turn(version: int) -> None:
    """A low-fill 3D pour tilts past pi/2: the recorded Euler angles must not jump by pi.

    Both worlds record the same pose columns; the learners of the 6-D pose read them.
    """
    from lfd_envs.rotations import euler_to_matrix

    env = gym.make(f"lfd/PandaPouring3D-v{version}")
    base = env.unwrapped
    # The commanded 6-D pose of a pour to 1.9 rad (pitch -1.9) from the start pose.
    start = base.task.start_movement()
    pose = np.tile(start, (len(TIME), 1))
    pose[:, 4] = -np.interp(TIME, [0.0, 3.0, 6.0], [0.0, 1.9, 1.9])
    rollout = execute(
        env, Trajectory(TIME, pose, base.task.movement_columns), context=[0.2, 0.3, 0.5]
    )
    angles = rollout.trajectory.select(("roll", "pitch", "yaw")).values
    assert angles[:, 1].min() < -np.pi / 2 - 0.2  # it went past the quarter turn
    assert np.abs(np.diff(angles, axis=0)).max() < 0.2  # and nothing jumped
    np.testing.assert_allclose(angles[-1], [0.0, -1.9, 0.0], atol=0.05)  # as commanded
    for row in angles[::20]:  # still the recorded rotation: the standard triple's matrix
        standard = np.array(row)
        standard[1] = np.clip(standard[1], -np.pi, np.pi)
        assert np.allclose(euler_to_matrix(*row), euler_to_matrix(*standard), atol=1e-12)


# ============================================ the task's pieces (no rollout: one world)
@pytest.fixture
def world_2d():
    """A new 2D liquid world (its construction is part of what the tests check)."""
    return gym.make("lfd/PandaPouring2D-v1").unwrapped


def test_the_context_gives_the_fill_and_the_target() -> None:
    """``100 c_0`` units in the pitcher; the target ``50 c_1`` (2D, 3D) or a full mug (1D).
    Reading the wrong component, the 1D target for 2D, or rounding a float32 context to
    float32 fails. The task's defaults: 1D, no lag, a full mug before any episode."""
    from lfd_envs.domains.pouring.liquid_task import LiquidPouringTask, context_amounts

    assert context_amounts([0.3]) == (30.0, 50.0)
    assert context_amounts(0.7) == (70.0, 50.0)
    assert context_amounts([0.6, 0.2]) == (60.0, 10.0)
    assert context_amounts([0.6, 0.2, 0.9]) == (60.0, 10.0)
    # a float32 context (an agent's) in double precision: 100 c_0 and 50 c_1 of its values
    single = np.array([0.3, 0.7], dtype=np.float32)
    assert context_amounts(single) == (100 * float(single[0]), 50 * float(single[1]))
    task = LiquidPouringTask(2, tau=0.05)
    assert task.target == 50.0 and task.liquid.tau == 0.05  # before any episode: a full mug
    default = LiquidPouringTask()  # 1D, no lag
    assert default.config.context_dims == 1 and default.liquid.tau == 0.0


def test_the_reset_fills_the_pitcher_and_sets_the_target(world_2d) -> None:
    """After a reset at ``(0.6, 0.2)``: 60 units in the pitcher, none elsewhere, target 10;
    drawn (``before_render``, what ``render()`` calls), the pitcher's liquid is a box of
    that volume, the mug's an empty cylinder, and there is no stream."""
    from lfd_envs.domains.pouring.liquid import UNIT_M3

    world_2d.reset(options={"context": [0.6, 0.2]})
    task, model = world_2d.task, world_2d.physics.model
    task.before_render(world_2d.physics)  # what render() draws
    liquid = task.liquid
    assert (liquid.initial, liquid.left, liquid.in_mug, liquid.spilled) == (60.0, 60.0, 0, 0)
    assert task.target == 10.0
    box, cylinder, jet = world_2d.physics.liquid_geoms
    assert 8 * np.prod(model.geom_size[box]) == pytest.approx(60 * UNIT_M3, rel=1e-12)
    assert model.geom_size[cylinder, 1] == 1e-4  # (the smallest drawn size)
    assert model.geom_pos[jet].tolist() == [0.0, 0.0, -1.0]


def test_the_liquid_pours_into_the_scene_s_mug(world_2d) -> None:
    """The liquid model's mug is the scene's: centred on the mug body, its floor the top of
    the mug's bottom plate (a floor off by the plate, or the stand's height, fails)."""
    world_2d.reset(options={"context": [0.6, 0.2]})
    physics, liquid = world_2d.physics, world_2d.task.liquid
    model, data = physics.model, physics.data
    plate = model.geom("mug_bottom").id
    assert liquid.mug_center == pytest.approx(tuple(data.xpos[model.body("mug").id][:2]))
    assert liquid.mug_floor_z == pytest.approx(data.geom_xpos[plate][2] + model.geom_size[plate][1])


def test_the_visuals_have_the_liquid_s_volumes_and_follow_its_stream(world_2d) -> None:
    """Drawn after a control period, the pitcher's box holds the liquid left, the mug's
    cylinder the liquid in the mug (volumes of the drawn geoms, m^3); a flowing stream is
    drawn from the pouring edge to where it lands. A wrong area, height or a hidden stream
    fails."""
    from lfd_envs.domains.pouring.liquid import UNIT_M3, edge_pose

    world_2d.reset(options={"context": [0.6, 0.2]})
    task, physics = world_2d.task, world_2d.physics
    model, liquid = physics.model, task.liquid
    liquid.reset(35.0, 25.0)
    edge = np.array([liquid.mug_center[0] + 0.05, 0.0, liquid.brim_z + 0.03])
    liquid.step(0.004, *edge_pose(2.0, 0.0, edge))
    assert liquid.stream_on
    liquid.advance_period = lambda *pose: 0.0  # the period leaves this state as it is
    task.after_period(physics)
    task.before_render(physics)  # what render() draws
    box, cylinder, jet = physics.liquid_geoms
    assert 8 * np.prod(model.geom_size[box]) == pytest.approx(liquid.left * UNIT_M3, rel=1e-12)
    radius, half_height = model.geom_size[cylinder, :2]
    volume = np.pi * radius**2 * 2 * half_height
    assert volume == pytest.approx(liquid.in_mug * UNIT_M3, rel=1e-12)
    points = liquid.stream_points(16)
    np.testing.assert_allclose(model.geom_pos[jet], (points[0] + points[-1]) / 2, atol=1e-12)
    length = np.linalg.norm(points[-1] - points[0])
    assert 2 * model.geom_size[jet, 1] == pytest.approx(length, rel=1e-12) and length > 0.02


@pytest.mark.render
def test_render_draws_the_liquid_of_its_moment() -> None:
    """``render()`` draws the liquid as it is then: the visuals follow the state only when a
    frame is drawn (``before_render``), so a frame after a pour shows the poured levels."""
    from lfd_envs.domains.pouring.liquid import UNIT_M3

    env = gym.make("lfd/PandaPouring1D-v1", render_mode="rgb_array", width=32, height=24)
    env.reset(seed=0, options={"context": [0.8]})
    physics = env.unwrapped.physics
    box = physics.liquid_geoms[0]
    for _ in range(30):  # tilted fully: the stream runs
        env.step(np.ones(1, dtype=np.float32))
    liquid = env.unwrapped.task.liquid
    assert 10.0 < liquid.left < 80.0
    drawn = 8 * np.prod(physics.model.geom_size[box])
    assert drawn != pytest.approx(liquid.left * UNIT_M3, rel=1e-6)  # not drawn yet
    env.render()
    drawn = 8 * np.prod(physics.model.geom_size[box])
    assert drawn == pytest.approx(liquid.left * UNIT_M3, rel=1e-12)
    env.close()


def test_the_liquid_is_stepped_with_the_pitcher_s_measured_motion(world_2d) -> None:
    """Every period gives the liquid its length, the pitcher's world rotation and frame
    origin, the origin's linear and the pitcher's angular velocity (world) at its middle:
    checked against central differences of the poses given while the arm tilts (a velocity
    of the centre of mass, in the body's frame, or the two swapped, fails)."""
    world_2d.reset(options={"context": [0.6, 0.2]})
    liquid = world_2d.task.liquid
    calls = []
    advance = liquid.advance_period

    def recorded(duration, rotation, origin, velocity, omega):
        calls.append(
            (duration, *(np.array(value) for value in (rotation, origin, velocity, omega)))
        )
        return advance(duration, rotation, origin, velocity, omega)

    liquid.advance_period = recorded
    try:
        for _ in range(12):
            world_2d.step(np.array([1.0]))  # tilt toward the largest tilt, rate-limited
    finally:
        del liquid.advance_period
    assert len(calls) == 12 and all(c[0] == pytest.approx(0.04, abs=1e-12) for c in calls)
    for (_, r0, p0, _, _), (_, r1, v1, w1), (_, r2, p2, _, _) in zip(
        calls[4:-2], [(c[0], c[1], c[3], c[4]) for c in calls[5:-1]], calls[6:], strict=True
    ):
        np.testing.assert_allclose((p2 - p0) / 0.08, v1, atol=5e-3)
        spin = (r2 - r0) / 0.08 @ r1.T  # skew(omega)
        np.testing.assert_allclose([spin[2, 1], spin[0, 2], spin[1, 0]], w1, atol=2e-2)
    assert np.linalg.norm(calls[-1][4]) > 0.5 and np.linalg.norm(calls[-1][3]) > 0.01


@pytest.mark.parametrize(("in_mug", "success"), [(9.0, True), (11.0, True), (8.75, False)])
def test_the_outcome_reports_the_amounts_and_success_within_one_unit(
    world_2d, in_mug: float, success: bool
) -> None:
    """``info``: the amounts, the target, the shortfall, success within 1 unit inclusive
    (target 10), and the record's last columns in the mug, left and spilled."""
    world_2d.reset(options={"context": [0.6, 0.2]})
    task, physics = world_2d.task, world_2d.physics
    task.liquid.reset(60.0 - in_mug, in_mug)
    info = task.outcome(physics)
    assert info == {
        "liquid_in_mug": in_mug,
        "liquid_spilled": 0.0,
        "liquid_left": 60.0 - in_mug,
        "liquid_initial": 60.0,
        "target": 10.0,
        "shortfall": 0.0,
        "is_success": success,
    }
    assert task.record(physics)[-3:].tolist() == [in_mug, 60.0 - in_mug, 0.0]
    assert task.record_columns[-3:] == ("liquid_in_mug", "liquid_left", "liquid_spilled")
    world_2d.reset(options={"context": [0.1, 0.9]})
    assert task.outcome(physics)["shortfall"] == pytest.approx(35.0)


def test_sensor_histories_read_vector_and_several_sensors_in_step_order() -> None:
    """``Physics.sensor_history`` (the reading the liquid's rows use): a vector sensor gives
    (nsample, dim) rows and several sensors their rows side by side, oldest first, each row
    the sensor's value at that step (``data.sensordata`` right after it); sensors without
    a history or of other lengths are refused, naming what was found."""
    import mujoco

    from lfd_envs.physics import Physics
    from lfd_envs.robot import make_panda_spec

    spec, handles = make_panda_spec()
    hand = {"objtype": mujoco.mjtObj.mjOBJ_XBODY, "objname": handles.hand}
    spec.add_sensor(type=mujoco.mjtSensor.mjSENS_FRAMEPOS, nsample=4, **hand)
    spec.add_sensor(type=mujoco.mjtSensor.mjSENS_FRAMEQUAT, nsample=4, **hand)
    spec.add_sensor(type=mujoco.mjtSensor.mjSENS_FRAMELINVEL, nsample=3, **hand)
    spec.add_sensor(type=mujoco.mjtSensor.mjSENS_FRAMEANGVEL, **hand)
    model = spec.compile()
    physics = Physics(model)
    physics.data.qvel[:7] = 0.5  # the hand moves
    readings = []
    for _ in range(6):  # more steps than samples: the ring has wrapped
        mujoco.mj_step(model, physics.data)
        readings.append(
            (physics.data.time - model.opt.timestep, physics.data.sensordata[:7].copy())
        )
    times, values = physics.sensor_history([0, 1])
    assert values.shape == (4, 7)
    np.testing.assert_allclose(times, [t for t, _ in readings[-4:]], rtol=0, atol=1e-12)
    np.testing.assert_array_equal(values, [row for _, row in readings[-4:]])
    np.testing.assert_array_equal(physics.sensor_history(1)[1], values[:, 3:])
    with pytest.raises(ValueError, match=r"one length.*found nsample \[4, 3\]"):
        physics.sensor_history([0, 2])
    with pytest.raises(ValueError, match=r"found nsample \[0\]"):
        physics.sensor_history(3)
