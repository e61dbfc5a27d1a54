"""Catch Motion's simulation core: pure Python, numpy and MuJoCo; never imports Blender.

Main entry points: ``episode.simulate(throw, config, seed=...)`` and ``python -m sim_core ...``.
"""

__version__ = "0.1.0"
