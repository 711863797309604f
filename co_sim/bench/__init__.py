"""Benchmarks: the co-simulation step, the plant FMU, the control block, campaigns, libcosim.

Each module runs as ``python -m co_sim.bench.<name>``; :mod:`co_sim.bench.timing`
is their one timing helper (statistics, CPU and machine description).
"""
