"""Every stage process pins the CPU code paths of numpy, OpenBLAS and torch (``stages.cpu_pins``)."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import yaml

from stages.cpu_pins import AVX2_PINS, CPU_PINS, _has_avx2

PROBE = (
    "import json, stages, numpy, torch, threadpoolctl\n"
    "from numpy._core._multiarray_umath import __cpu_features__ as f\n"
    "blas = [i.get('architecture') for i in threadpoolctl.threadpool_info() if i['internal_api'] == 'openblas']\n"
    "print(json.dumps({'v4': f['X86_V4'], 'torch': torch.backends.cpu.get_cpu_capability(), 'blas': blas,\n"
    "                  'env': {k: __import__('os').environ.get(k) for k in %r}}))\n"
)


def _probe(env: dict) -> dict:
    keys = [*CPU_PINS, *AVX2_PINS]
    out = subprocess.run([sys.executable, "-c", PROBE % keys], env=env, capture_output=True, text=True, check=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


def _clean_env() -> dict:
    return {k: v for k, v in os.environ.items() if k not in CPU_PINS | AVX2_PINS}


def test_a_stage_process_runs_the_avx2_code_paths():
    got = _probe(_clean_env())
    assert got["v4"] is False  # numpy's AVX-512 kernels are not dispatched, whatever the CPU has
    assert "AVX512" not in got["torch"]
    assert all(got["env"][k] == v for k, v in CPU_PINS.items())
    if _has_avx2():
        assert all(got["env"][k] == v for k, v in AVX2_PINS.items())
        assert got["blas"] == ["Haswell"] and got["torch"] == "AVX2", got
    else:  # forcing AVX2 code on a CPU without it would crash
        assert not any(got["env"][k] for k in AVX2_PINS), got


def test_a_variable_the_user_set_is_kept():
    env = _clean_env() | {"ONEDNN_MAX_CPU_ISA": "SSE41"}
    assert _probe(env)["env"]["ONEDNN_MAX_CPU_ISA"] == "SSE41"


def test_every_dvc_stage_depends_on_the_pins():
    stages = yaml.safe_load(open("dvc.yaml"))["stages"]
    missing = [n for n, s in stages.items() if "stages/cpu_pins.py" not in s.get("do", s)["deps"]]
    assert not missing, missing


def test_a_cpu_without_avx2_gets_only_the_caps(monkeypatch):
    """OpenBLAS's core type and torch's capability force a code path: on an older CPU they are left unset."""
    import stages.cpu_pins as cp

    for k in CPU_PINS | AVX2_PINS:
        monkeypatch.delenv(k, raising=False)
    monkeypatch.setattr(cp, "_has_avx2", lambda: False)
    assert cp.pin_cpu_paths() == CPU_PINS
    assert not any(k in os.environ for k in AVX2_PINS)
    monkeypatch.setattr(cp, "_has_avx2", lambda: True)
    assert cp.pin_cpu_paths() == AVX2_PINS  # the caps are set already: only the forced paths are new
