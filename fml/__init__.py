"""fml: a reproducible study of forward model learning agents for motion control.

Dockhorn & Kruse (2020), "Forward Model Learning for Motion Control Tasks". Read top-down:
``types`` (shapes, Protocols) -> ``envs`` (tasks) -> ``models`` -> ``planners`` -> ``agents`` ->
``experiment`` (protocol, store, sweeps) -> ``analysis``; ``reference`` holds the paper's data.
"""

import os as _os

__version__ = "0.1.0"

PORTABLE_CPU = {
    "MKL_CBWR": "COMPATIBLE",
    "ATEN_CPU_CAPABILITY": "avx2",
    "DNNL_MAX_CPU_ISA": "AVX2",
    "ONEDNN_MAX_CPU_ISA": "AVX2",
}
"""CPU-dispatch settings forced on import, before torch loads, so that the torch baselines give
the same episodes on any x86-64 machine with AVX2, Intel or AMD: MKL's conditional-numerical-
reproducibility branch ``COMPATIBLE`` (SSE2 without approximation instructions: MKL's only branch
that is the same on Intel and other vendors' CPUs; its ``AVX2`` branch exists on Intel CPUs only,
elsewhere MKL silently takes its own choice), ATen's vectorised kernels and oneDNN's ISA held at
the AVX2 level (and oneDNN switched off in :func:`fml.agents.torch_utils.setup_torch`). Values
set outside are overridden. The cost: SAC ~2x slower, the others unchanged
(``benchmarks/portable_cpu.py``, ``docs/reproducibility.md``). ``FML_CPU_PIN=off`` (for that
benchmark, never for stored runs: sweeps refuse it) leaves the machine's own choice."""

NUMERICS = "mkl=COMPATIBLE,aten=avx2,onednn=off"
"""The pin's numeric level, part of the identity of every torch agent's run
(:mod:`fml.experiment.identity`): runs made at another level (the ``AVX2`` branch before
2026-12-17) are other runs, never mixed with these."""

CPU_PINNED = _os.environ.get("FML_CPU_PIN", "on") != "off"
"""Whether :data:`PORTABLE_CPU` is in force in this process."""
if CPU_PINNED:
    _os.environ.update(PORTABLE_CPU)
