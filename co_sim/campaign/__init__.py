"""Fault campaigns: the plan, one task, the rows file, the figure, the runner and executors.

:mod:`~co_sim.campaign.plan` lists the tasks, :mod:`~co_sim.campaign.task` runs
one into a row, :mod:`~co_sim.campaign.rows` keeps the rows file and the CSV,
:mod:`~co_sim.campaign.figure` draws the outcome grid, and
:mod:`~co_sim.campaign.runner` runs a plan on one of the
:mod:`~co_sim.campaign.executors` (inline, local pool, Dask) into a directory.
"""
