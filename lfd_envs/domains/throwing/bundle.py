"""The throwing task for the experiments: ``lfd/PandaThrowing-v1``'s bundle (thesis chapter 5)."""

from __future__ import annotations

from lfd_envs.bundle import (
    DatabaseKind,
    LearnerSpec,
    RLSettings,
    TaskBundle,
    fixed_test_contexts,
)
from lfd_envs.database import DemonstrationDatabase
from lfd_envs.domains.throwing.database import make_throwing_database, throwing_goals
from lfd_envs.domains.throwing.task import CAN_COLUMNS, ThrowingTask, evaluation_goals


def build_database(quick: bool, n_jobs: int) -> DemonstrationDatabase:
    """The thesis's 200 placing and 260 throwing demonstrations (quick: 10 and 10)."""
    goals = throwing_goals(10, 10) if quick else None
    return make_throwing_database(goals, n_jobs=n_jobs)


#: The domain's tasks (registered by ``import lfd_envs``).
TASKS = (
    TaskBundle(
        name="throwing",
        env_id="lfd/PandaThrowing-v1",
        entry_point="lfd_envs.domains.throwing:make_throwing",
        # At most 5 s at 240 Hz: the 2.66 s movement, then the can's flight and roll.
        max_episode_steps=1200,
        make_task=ThrowingTask,
        # The thesis's 5 x 5 goal grid (n_test: goals evenly spread along it).
        test_contexts=fixed_test_contexts(evaluation_goals, spread=True),
        cost_unit="m",
        description="put a can down on a floor goal, or throw it (chapter 5)",
        # v2: the final-position rule (the can at T when it rests there) and the landing
        # and resting positions. v3: the servos' feed-forward includes the armature, so
        # the recorded movements change (slightly). v4: the oracle's commanded joints
        # beside the recorded ones (the learners fit the commanded robot part).
        database=DatabaseKind(
            "throwing", 4, build_database, "200 placing, 260 throwing; commanded and recorded"
        ),
        rl=RLSettings(
            learners={
                "ActiveImitation": LearnerSpec(
                    "active-imitation", quick={"n_evaluations": 15, "entropy_grid": 3}
                )
            },
            n_basis=30,
            basis="chapter5",
            demonstration_stream=(1000, 5),
            # scripts/tune_rl.py on 3 development goals (docs/results/rl-tuning): per-goal
            # CMA-ES after 300 rollouts 0.020 m at sigma0 0.1 (0.024 at 0.03, 0.023 at 0.3,
            # 0.41 at 1; spread 4: 0.09-1.3), the episodic PPO after 1000 rollouts 0.063 m
            # at a standard deviation of 0.1 (0.25 at 0.3, 0.41 at 1, 0.30 at 0.03).
            spread=2.0,
            cma_sigma0=0.1,
            episodic_log_std=-2.303,
        ),
        object_columns=CAN_COLUMNS,
    ),
)
