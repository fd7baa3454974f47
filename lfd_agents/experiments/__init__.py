"""The thesis's experiments, one study per subject, registered by their own modules.

Each study is a package with its methods (library functions), its ``study`` module (the
run functions, builders and summaries it registers with
:mod:`~lfd_agents.experiments.registry`) and its ``figures``:
:mod:`~lfd_agents.experiments.rhythmic` (chapter 3), :mod:`~.pouring` (chapter 4),
:mod:`~.throwing` (chapter 5) and :mod:`~.rl_comparison` (RL baselines, one experiment
per task). What they share: :mod:`~.registry` (``lfd list``, ``lfd run``),
:mod:`~.learners` (the thesis's learners built from a task's bundle), :mod:`~.databases`
(cached demonstration databases), :mod:`~.statistics` (the claims' tests) and the
:mod:`~.demo` of ``lfd demo``. Studies read a task only through its bundle
(:func:`lfd_envs.registration.task_bundle`).
"""
