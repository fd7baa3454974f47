"""Reinforcement-learning baselines against the learners from demonstration, per task.

:mod:`~lfd_agents.experiments.rl_comparison.methods` trains PPO, SAC and episodic PPO
(stable-baselines3, the ``rl`` extra) and the task's learners from demonstration on one
task, evaluated alike; :mod:`~.study` registers ``rl-<task>`` for every registered task
whose bundle has RL settings (a user's own task included); :mod:`~.figures` draws the
curves.
"""
