"""Utilities every layer may use.

Atomic files and tables (:mod:`~rewardlfd.util.io`), the stage cache
(:mod:`~rewardlfd.util.cache`), the output folder (:mod:`~rewardlfd.util.outdir`), the data
folders (:mod:`~rewardlfd.util.paths`) and the run's one executor (:mod:`~rewardlfd.util.jobs`).
"""
