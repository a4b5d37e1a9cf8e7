"""CPU code paths pinned for every stage process: machines with other instruction sets run the same kernels.

numpy, OpenBLAS and torch pick their kernels from the machine's instruction set at run time, and their AVX-512
kernels round differently from their AVX2 ones: a synthetic sequence written with numpy's AVX-512 kernels differs
from one written with its AVX2 kernels, and so does every stage after it (README "Reproducible on other
machines"; that two machines then agree byte for byte is the aim, not shown). ``stages/__init__.py`` calls
``pin_cpu_paths`` before any stage imports numpy or torch; a variable the user has set is left as it is, and
worker processes inherit the environment. Every DVC stage depends on this file: a changed pin changes results.
"""

import os

#: environment variable -> value: caps that are safe on any CPU (a library takes the lower of the cap and the CPU's)
CPU_PINS = {
    "NPY_DISABLE_CPU_FEATURES": "X86_V4 AVX512_ICL AVX512_SPR",  # numpy's dispatched AVX-512 kernels (sin, exp, ...)
    "ONEDNN_MAX_CPU_ISA": "AVX2",  # torch's oneDNN convolutions
}
#: ... and the ones that force a code path, set only on a CPU with AVX2 and FMA (forced on an older CPU, they would
#: run instructions it lacks)
AVX2_PINS = {
    "OPENBLAS_CORETYPE": "Haswell",  # OpenBLAS's AVX2 kernels (it would take SkylakeX's on AVX-512)
    "ATEN_CPU_CAPABILITY": "avx2",  # torch's own vectorised kernels
}


def _has_avx2() -> bool:
    try:
        with open("/proc/cpuinfo") as f:
            flags = next((line for line in f if line.startswith("flags")), "").split()
    except OSError:
        return False
    return "avx2" in flags and "fma" in flags


def pin_cpu_paths() -> dict[str, str]:
    """Set every ``CPU_PINS`` variable (and ``AVX2_PINS`` on a CPU with AVX2 and FMA) that the environment does not
    set yet. Returns what it set. Effective only before numpy and torch are imported."""
    pins = CPU_PINS | (AVX2_PINS if _has_avx2() else {})
    set_now = {k: v for k, v in pins.items() if k not in os.environ}
    os.environ.update(set_now)
    return set_now

