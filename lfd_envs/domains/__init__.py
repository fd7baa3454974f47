"""The task domains: one folder each, with its scene, task, teacher and datasets.

``pouring`` (chapter 4), ``throwing`` (chapter 5), ``wiping`` (chapter 3) and the example
``reach``. Everything a domain knows (its constants, evaluation grids, thesis settings)
lives in its folder; the generic modules of ``lfd_envs`` and ``lfd_agents`` never import
a domain (``tests/test_architecture.py``).
"""
