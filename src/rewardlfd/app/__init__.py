"""The application layer: the run, its configuration, its files and the sweeps.

It is the only layer that joins the optimiser with the full-body robot and with the report.

==================================  ============================================================
module                              what
==================================  ============================================================
:mod:`~rewardlfd.app.config`        the run's configuration (aggregates every stage's settings)
:mod:`~rewardlfd.app.run`           ``rewardlfd run``: the stages declared as data, one loop
:mod:`~rewardlfd.app.outputs`       the run's files: trajectories, figures, summary, report
:mod:`~rewardlfd.app.sweep`         ``rewardlfd sweep`` on ``dask.distributed``
==================================  ============================================================
"""
