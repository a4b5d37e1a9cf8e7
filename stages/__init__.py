"""Thin typer CLIs, one per DVC stage: read params, call ``pipeline``, write outputs.

Importing this package (every ``python -m stages.<stage>`` and the ``radseg`` CLI does, before numpy or torch
is loaded) pins the CPU code paths of numpy, OpenBLAS and torch (``stages.cpu_pins``).
"""

from stages.cpu_pins import pin_cpu_paths

pin_cpu_paths()  # numpy's and OpenBLAS's pins take only where numpy is not loaded yet, as in a stage's process
