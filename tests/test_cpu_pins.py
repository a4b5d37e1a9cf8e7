"""Every stage process pins the CPU code paths of numpy, OpenBLAS and torch (``stages.cpu_pins``)."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import yaml

from stages.cpu_pins import CPU_PINS, _has_avx2

PROBE = (
    "import json, stages, numpy, torch, threadpoolctl\n"
    "from numpy._core._multiarray_umath import __cpu_features__ as f\n"
    "blas = [i.get('architecture') for i in threadpoolctl.threadpool_info() if i['internal_api'] == 'openblas']\n"
    "print(json.dumps({'v4': f['X86_V4'], 'torch': torch.backends.cpu.get_cpu_capability(), 'blas': blas,\n"
    "                  'env': {k: __import__('os').environ.get(k) for k in %r}}))\n"
)


def _probe(env: dict) -> dict:
    keys = [*CPU_PINS, "OPENBLAS_CORETYPE"]
    out = subprocess.run([sys.executable, "-c", PROBE % keys], env=env, capture_output=True, text=True, check=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


def _clean_env() -> dict:
    return {k: v for k, v in os.environ.items() if k not in CPU_PINS and k != "OPENBLAS_CORETYPE"}


def test_a_stage_process_runs_the_avx2_code_paths():
    got = _probe(_clean_env())
    assert got["v4"] is False  # numpy's AVX-512 kernels are not dispatched, whatever the CPU has
    assert "AVX512" not in got["torch"]
    assert all(got["env"][k] == v for k, v in CPU_PINS.items())
    if _has_avx2():
        assert got["env"]["OPENBLAS_CORETYPE"] == "Haswell" and got["blas"] == ["Haswell"], got


def test_a_variable_the_user_set_is_kept():
    env = _clean_env() | {"ONEDNN_MAX_CPU_ISA": "SSE41"}
    assert _probe(env)["env"]["ONEDNN_MAX_CPU_ISA"] == "SSE41"


def test_every_dvc_stage_depends_on_the_pins():
    stages = yaml.safe_load(open("dvc.yaml"))["stages"]
    missing = [n for n, s in stages.items() if "stages/cpu_pins.py" not in s.get("do", s)["deps"]]
    assert not missing, missing
