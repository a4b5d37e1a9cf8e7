"""dvc.yaml's dependency layout: the raw scans are walked by one stage; localization outs are its variants."""

from __future__ import annotations

import pytest
import yaml

from pipeline.config import Params


def _stages():
    return yaml.safe_load(open("dvc.yaml"))["stages"]


def _deps(stage: dict) -> list[str]:
    return list(stage.get("do", stage).get("deps", []))


def test_only_index_raw_walks_the_raw_folders():
    """No per-scan or evaluation stage depends on a raw folder of scans: they depend on its manifest.

    A folder dependency is walked file by file on every `dvc status`, once per stage that lists it;
    the scan folders hold thousands of files (the reason a no-op `dvc repro` took 37 s)."""
    for name, stage in _stages().items():
        if name in ("simulate", "index_raw"):
            continue
        for d in _deps(stage):
            if d.startswith("${data.raw_dir}"):
                last = d.removeprefix("${data.raw_dir}").strip("/").split("/")[-1]
                small = last == "calib" or "." in last   # one file, or the 4-file calib folder
                assert small, f"{name}: depends on raw folder {d}; depend on ${{data.work_dir}}/manifest/... instead"
            assert not d.startswith("data/raw"), f"{name}: {d} hard-codes the raw folder"
    assert _deps(_stages()["index_raw"])[-1] == "${data.raw_dir}"


def test_localization_stage_outs_are_the_variants():
    stage = _stages()["localize_osm"]
    assert stage["foreach"] == "${data.test}"
    do = stage["do"]
    assert do["cmd"] == "python -m stages.localize_osm --sequence ${item}"   # every localization.variants
    want = [f"${{localization.out_dir}}/{v}/${{item}}{ext}" for v in Params().localization.variants
            for ext in (".txt", ".tum", "")]
    assert sorted(do["outs"]) == sorted(want)


def test_bytecode_caches_are_not_part_of_a_code_dependency():
    """A process that imports pipeline/io writes pipeline/io/__pycache__/*.pyc (unless PYTHONDONTWRITEBYTECODE):
    if DVC hashed those, a fresh `make repro` would record other hashes than the committed dvc.lock."""
    from pathlib import Path

    from dvc.repo import Repo

    root = Path(__file__).resolve().parents[1]
    repo = Repo(str(root))
    for p in ("pipeline/io/__pycache__/boreas.cpython-311.pyc", "stages/__pycache__", "pipeline/x.pyc"):
        assert repo.dvcignore.is_ignored(repo.fs, str(root / p)), p
    assert not repo.dvcignore.is_ignored(repo.fs, str(root / "pipeline/io/boreas.py"))


def test_an_interrupted_atomic_write_is_not_part_of_a_folder_dependency(tmp_path):
    """A stage killed while writing leaves atomic_path's temporary beside its target; evaluate_labels depends
    on the whole labels folder, whose hash it would change (a queued experiment then reran evaluate_labels)."""
    from pathlib import Path

    from dvc.repo import Repo

    from pipeline.atomic import atomic_path

    root = Path(__file__).resolve().parents[1]
    repo = Repo(str(root))
    target = root / "data/work/labels/s.zarr"
    with pytest.raises(RuntimeError), atomic_path(tmp_path / "s.zarr") as tmp:  # the name it would leave behind
        name = tmp.name if tmp.parent == tmp_path else tmp.parent.name
        raise RuntimeError("killed")
    for left in (name, ".s.zarr.old"):  # the temporary, and the old folder while a folder is swapped
        assert repo.dvcignore.is_ignored(repo.fs, str(target.parent / left)), left
    assert not repo.dvcignore.is_ignored(repo.fs, str(target))


def test_only_git_tracked_outputs_skip_the_dvc_cache():
    """An output with ``cache: false`` is neither in DVC's cache nor (unless git tracks it) in a queued
    experiment's copy of the workspace, so `dvc exp run --queue` reran its stage (training, ~7 min) every time.
    Only the git-tracked results may skip the cache."""
    import subprocess

    params = yaml.safe_load(open("params.yaml"))
    uncached = []
    for name, stage in _stages().items():
        body = stage.get("do", stage)
        for kind in ("outs", "metrics", "plots"):
            for out in body.get(kind, []):
                if isinstance(out, dict):
                    (path, opts), = out.items()
                    if opts and opts.get("cache") is False:
                        uncached.append((name, path))
    assert uncached, "the report's results/ files are expected to be git-tracked, uncached outputs"
    for name, path in uncached:
        section, key = path.strip("${}").split(".") if path.startswith("${") else (None, None)
        real = params[section][key] if section else path
        tracked = subprocess.run(["git", "ls-files", "--error-unmatch", real], capture_output=True).returncode == 0
        assert tracked, f"{name}: output {real} has cache: false but git does not track it (a queued experiment reruns it)"


def test_a_stage_that_lists_its_parameters_one_by_one_lists_all_of_them():
    """A stage names its params.yaml section whole or every field of it: a field left out of the list is a
    parameter that changes the stage's output without DVC rerunning it (render_bev's vote once was)."""
    params = Params()
    for name, stage in _stages().items():
        section = getattr(params, name, None)
        if section is None or not hasattr(type(section), "model_fields"):
            continue
        listed = [p for p in stage.get("do", stage).get("params", []) if isinstance(p, str)]
        if name in listed:
            continue
        missing = [f for f in type(section).model_fields if f"{name}.{f}" not in listed]
        assert not missing, f"dvc.yaml stage {name} lists some of its parameters but not {missing}"
