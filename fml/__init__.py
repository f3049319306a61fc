"""fml: a reproducible study of forward model learning agents for motion control.

Dockhorn & Kruse (2020), "Forward Model Learning for Motion Control Tasks". Read top-down:
``types`` (shapes, Protocols) -> ``envs`` (tasks) -> ``models`` -> ``planners`` -> ``agents`` ->
``experiment`` (protocol, store, sweeps) -> ``analysis``; ``reference`` holds the paper's data.
"""

import os as _os

__version__ = "0.1.0"

PORTABLE_CPU = {
    "MKL_CBWR": "AVX2",
    "ATEN_CPU_CAPABILITY": "avx2",
    "DNNL_MAX_CPU_ISA": "AVX2",
    "ONEDNN_MAX_CPU_ISA": "AVX2",
}
"""CPU-dispatch settings forced on import, before torch loads, so that the torch baselines give
the same episodes on any x86-64 machine with AVX2 (Intel since 2013, AMD since 2017): MKL's
conditional-numerical-reproducibility branch, ATen's vectorised kernels and oneDNN's ISA all
held at the AVX2 level whatever the CPU offers above it (and oneDNN is switched off in
:func:`fml.agents.torch_utils.setup_torch`). Values set outside are overridden. MKL's
``COMPATIBLE`` branch would cover older CPUs too but makes SAC 2.1x slower; the AVX2 level costs
about 5% (``benchmarks/portable_cpu.py``, ``docs/reproducibility.md``). ``FML_CPU_PIN=off`` (for
that benchmark, never for stored runs: sweeps refuse it) leaves the machine's own choice."""

CPU_PINNED = _os.environ.get("FML_CPU_PIN", "on") != "off"
"""Whether :data:`PORTABLE_CPU` is in force in this process."""
if CPU_PINNED:
    _os.environ.update(PORTABLE_CPU)
