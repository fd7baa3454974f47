"""The Panda model against Franka's published kinematics, limits and the hand's function."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from lfd_envs.control.impedance import cartesian_impedance_torques
from lfd_envs.physics import Physics
from lfd_envs.robot import HOME_QPOS, JOINT_LIMITS, TORQUE_LIMITS, VELOCITY_LIMITS, panda
from lfd_envs.robot.kinematics import dh_transform, flange_pose, forward_kinematics
from lfd_envs.robot.panda import make_panda_spec


def _rotation_angle(a: np.ndarray, b: np.ndarray) -> float:
    # 2 arcsin(|A - B|_F / sqrt(8)) is the angle of A^T B, accurate near zero.
    return float(2 * np.arcsin(min(np.linalg.norm(a - b) / np.sqrt(8.0), 1.0)))


@pytest.mark.parametrize(
    "base_pos, base_quat",
    [
        ((0.0, 0.0, 0.0), (1.0, 0.0, 0.0, 0.0)),
        ((0.3, -0.2, 0.75), (0.9238795, 0.0, 0.0, 0.3826834)),
    ],
)
def test_flange_matches_dh_forward_kinematics(base_pos, base_quat) -> None:
    spec, _ = make_panda_spec()
    base = spec.body("link0")
    base.pos = list(base_pos)
    base.quat = list(base_quat)
    physics = Physics(spec.compile())
    rng = np.random.default_rng(0)
    worst_pos = worst_rot = 0.0
    for _ in range(25):
        q = rng.uniform(JOINT_LIMITS[:, 0], JOINT_LIMITS[:, 1])
        physics.set_arm_qpos(q)
        measured = physics.site_pose_in_base("flange")
        expected = flange_pose(q)
        worst_pos = max(worst_pos, float(np.linalg.norm(measured[:3, 3] - expected[:3, 3])))
        worst_rot = max(worst_rot, _rotation_angle(measured[:3, :3], expected[:3, :3]))
    assert worst_pos < 1e-6
    assert worst_rot < 1e-6


def test_dh_transform_of_known_pose() -> None:
    # Zero configuration by hand (see the derivation in lfd_envs.robot.panda): the flange
    # sits at (a7, 0, d1 + d3 + d5 - d_F) pointing down.
    frames = forward_kinematics(np.zeros(7))
    np.testing.assert_allclose(
        frames[-1][:3, 3], [0.088, 0.0, 0.333 + 0.316 + 0.384 - 0.107], atol=1e-12
    )
    np.testing.assert_allclose(frames[-1][:3, 2], [0.0, 0.0, -1.0], atol=1e-12)
    # A pure twist has no translation and rotates about x.
    t = dh_transform(0.0, 0.0, np.pi / 2, 0.0)
    np.testing.assert_allclose(t[:3, :3], [[1, 0, 0], [0, 0, -1], [0, 1, 0]], atol=1e-12)


def test_forward_kinematics_rejects_bad_shape() -> None:
    with pytest.raises(ValueError, match=r"q has shape \(6,\), expected \(7,\)"):
        forward_kinematics(np.zeros(6))


def test_ranges_and_limits_are_the_published_ones() -> None:
    model = panda.build_panda_model()
    published_ranges = np.array(
        [[-2.8973, 2.8973], [-1.7628, 1.7628], [-2.8973, 2.8973], [-3.0718, -0.0698],
         [-2.8973, 2.8973], [-0.0175, 3.7525], [-2.8973, 2.8973]]
    )  # fmt: skip
    ranges = np.array([model.joint(f"joint{i}").range for i in range(1, 8)])
    np.testing.assert_array_equal(ranges, published_ranges)
    assert all(model.joint(f"joint{i}").limited for i in range(1, 8))
    torque = np.array([87.0] * 4 + [12.0] * 3)
    for i in range(7):
        actuator = model.actuator(f"torque{i + 1}")
        np.testing.assert_array_equal(actuator.ctrlrange, [-torque[i], torque[i]])
        np.testing.assert_array_equal(actuator.forcerange, [-torque[i], torque[i]])
        assert actuator.trnid[0] == model.joint(f"joint{i + 1}").id
    np.testing.assert_array_equal(TORQUE_LIMITS, torque)
    np.testing.assert_array_equal(VELOCITY_LIMITS, [2.175] * 4 + [2.61] * 3)
    np.testing.assert_array_equal(JOINT_LIMITS, published_ranges)


def test_names_inertials_damping_and_primitive_collision_geoms() -> None:
    model = panda.build_panda_model()
    for name in ("flange", "tcp"):
        assert mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, name) >= 0
    for i, (mass, com, _) in enumerate(panda.LINK_INERTIALS, start=1):
        body = model.body(f"link{i}")
        assert body.mass[0] == pytest.approx(mass)
        np.testing.assert_allclose(body.ipos, com, atol=1e-12)
        joint = model.joint(f"joint{i}")
        assert joint.damping[0] == pytest.approx(panda.JOINT_DAMPING[i - 1])
        assert joint.armature[0] == pytest.approx(panda.JOINT_ARMATURE[i - 1])
    robot_bodies = {model.body(n).id for n in ("link0", *[f"link{i}" for i in range(1, 8)], "hand")}
    primitives = {
        mujoco.mjtGeom.mjGEOM_CAPSULE,
        mujoco.mjtGeom.mjGEOM_CYLINDER,
        mujoco.mjtGeom.mjGEOM_BOX,
    }
    robot_geoms = [g for g in range(model.ngeom) if model.geom_bodyid[g] in robot_bodies]
    assert len(robot_geoms) >= 14
    assert all(mujoco.mjtGeom(model.geom_type[g]) in primitives for g in robot_geoms)


def test_home_pose_has_no_contacts_and_stays_put_under_gravity_compensation() -> None:
    physics = Physics(panda.build_panda_model())
    physics.set_arm_qpos(HOME_QPOS)
    assert physics.data.ncon == 0
    for _ in range(500):
        mujoco.mj_step1(physics.model, physics.data)
        physics.data.ctrl[physics.robot.arm_actuators] = physics.arm_bias()
        mujoco.mj_step2(physics.model, physics.data)
    assert np.max(np.abs(physics.arm_qpos() - HOME_QPOS)) < 1e-3
    assert physics.unstable_reason() is None


def test_gripper_opens_to_8cm_and_holds_a_can_while_the_arm_moves() -> None:
    spec, _ = make_panda_spec()
    can = spec.worldbody.add_body(name="can", pos=[0.0, 0.0, 0.0])
    can.add_freejoint()
    can.add_geom(
        type=mujoco.mjtGeom.mjGEOM_CYLINDER, size=[0.03, 0.05, 0.0], mass=0.2,
        friction=[1.0, 0.01, 0.001], condim=4, contype=panda.WORLD_CONTYPE,
        conaffinity=panda.WORLD_CONAFFINITY,
    )  # fmt: skip
    physics = Physics(spec.compile())
    physics.set_arm_qpos(HOME_QPOS)
    physics.set_gripper(0.04)
    physics.forward()
    assert physics.gripper_opening() == pytest.approx(0.08)
    # Put the can between the open fingers, then close them.
    can_joint = physics.model.joint(physics.model.body("can").jntadr[0])
    adr = can_joint.qposadr[0]
    physics.data.qpos[adr : adr + 3] = physics.tcp_pos() - [0.0, 0.0, 0.012]  # clear of the palm
    physics.data.qpos[adr + 3 : adr + 7] = [1.0, 0.0, 0.0, 0.0]
    physics.forward()
    target = physics.tcp_pos()
    quat = physics.tcp_quat()
    model, data = physics.model, physics.data

    def run(seconds: float, pos: np.ndarray) -> None:
        for _ in range(int(seconds / physics.timestep)):
            mujoco.mj_step1(model, data)
            data.ctrl[physics.robot.arm_actuators] = cartesian_impedance_torques(
                model, data, pos, quat
            )
            mujoco.mj_step2(model, data)

    physics.command_gripper(0.0)
    run(0.5, target)
    grip = physics.gripper_opening()
    assert 0.055 < grip < 0.062  # stopped by the 6 cm can
    offset = data.xpos[model.body("can").id] - physics.tcp_pos()
    for k in range(1, 11):  # lift 15 cm and swing sideways over 2 s
        run(0.2, target + k / 10 * np.array([0.0, 0.1, 0.15]))
    run(0.5, target + np.array([0.0, 0.1, 0.15]))
    drift = data.xpos[model.body("can").id] - physics.tcp_pos() - offset
    assert np.linalg.norm(drift) < 0.005
    assert physics.unstable_reason() is None
