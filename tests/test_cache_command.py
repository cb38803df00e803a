"""``rewardlfd cache info|clear``: where the caches are, their sizes, and their removal."""

from __future__ import annotations

import json
from pathlib import Path

from rewardlfd.cli import main


def test_info_and_clear(tmp_path: Path, monkeypatch, capsys) -> None:
    generated = tmp_path / "gen-cache"
    (generated / "demos-generated-v1-seed0").mkdir(parents=True)
    (generated / "demos-generated-v1-seed0" / "P01_T01.c3d").write_bytes(b"x" * 1000)
    (generated / "someone-elses.txt").write_text("kept: not ours")
    out = tmp_path / "out"
    (out / ".cache").mkdir(parents=True)
    (out / ".cache" / "ingest.npz").write_bytes(b"y" * 500)
    (out / "summary.json").write_text("{}")
    monkeypatch.setenv("REWARDLFD_CACHE_DIR", str(generated))
    assert main(["cache", "info", "--out", str(out), "--json"]) == 0
    rows = {r["cache"]: r for r in json.loads(capsys.readouterr().out)["caches"]}
    assert rows["generated demonstrations"]["bytes"] == 1000
    assert rows["stage results of the run"] == {
        "cache": "stage results of the run",
        "folder": str(out / ".cache"),
        "bytes": 500,
        "files": 1,
    }
    assert main(["cache", "clear", "--out", str(out)]) == 0
    assert "removed 0.0 MB in 1 files" in capsys.readouterr().out
    assert not (generated / "demos-generated-v1-seed0").exists()
    assert (generated / "someone-elses.txt").exists() and (out / "summary.json").exists()
    assert not list((out / ".cache").iterdir())
    assert not (out / ".rewardlfd.lock").exists()
