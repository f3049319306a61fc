"""fml: a reproducible study of forward model learning agents for motion control.

Dockhorn & Kruse (2020), "Forward Model Learning for Motion Control Tasks". Read top-down:
``types`` (shapes, Protocols) -> ``envs`` (tasks) -> ``models`` -> ``planners`` -> ``agents`` ->
``experiment`` (protocol, store, sweeps) -> ``analysis``; ``reference`` holds the paper's data.
"""

__version__ = "0.1.0"
