"""bench/timed_repro.py reads DVC's stage lines and radseg's resource lines into a per-stage table."""

from __future__ import annotations

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "bench"))

from speed_table import repro_figure  # noqa: E402
from timed_repro import parse, table  # noqa: E402

from stages.common import log_resources  # noqa: E402


def test_resource_line_round_trips_through_the_parser(tmp_path, capsys):
    log_resources("refine_labels", 12.34, 10.0)
    line = capsys.readouterr().err.strip()
    raw = tmp_path / "raw" / "s1" / "applanix"
    raw.mkdir(parents=True)
    (raw / "radar_poses.csv").write_text("GPSTime,easting,northing\n0,0,0\n1,300,400\n2,300,900\n")  # 1.0 km
    stages = parse([(0.0, "Running stage 'refine_labels@s1':\n"), (12.5, line), (13.0, "Running stage 'report':\n")])
    assert [s["stage"] for s in stages] == ["refine_labels@s1", "report"]
    assert stages[0]["wall_s"] == 12.3 and stages[0]["cpu_s"] >= 10.0 and stages[0]["rss_mb"] > 0
    text = table(stages, 60.0, tmp_path / "raw", "dvc repro")
    assert "| `refine_labels@s1` | 12.3 |" in text and "12 (1.00 km)" in text
    assert "`report` | (no radseg stage line)" in text and "**1.0 min**" in text
    with_install = table(stages, 60.0, tmp_path / "raw", "dvc repro", install_s=30.0)
    assert with_install.startswith("`make install` 30 s + `dvc repro` 1.0 min")
    assert "**1.5 min** in all (make repro)" in with_install
    # bench/speed_table.py reads the total back from the file timed_repro writes
    (tmp_path / "times.md").write_text(with_install)
    assert repro_figure(tmp_path / "times.md")[0] == "1.5 min (install included)"
    (tmp_path / "times.md").write_text(text)
    assert repro_figure(tmp_path / "times.md")[0] == "1.0 min (dvc repro only, install not included)"
