"""``rewardlfd demos generate | check | angles``."""

from __future__ import annotations

import json

import numpy as np
import pandas as pd
import pytest

from rewardlfd.cli import main
from rewardlfd.mocap import read_c3d, recording_angles


def test_generate_check_angles(tmp_path, capsys):
    out = tmp_path / "gen"
    assert (
        main(
            [
                "demos",
                "generate",
                "--out",
                str(out),
                "--seed",
                "1",
                "--participants",
                "4",
                "--trials",
                "2",
            ]
        )
        == 0
    )
    captured = capsys.readouterr()
    assert "GENERATED" in captured.err and captured.out == ""  # status on stderr
    (out / "P04_T02.c3d").write_bytes(b"broken")

    assert main(["demos", "check", str(out)]) == 0
    text = capsys.readouterr().out
    assert "GENERATED" in text
    lines = [line.split("\t") for line in text.splitlines() if not line.startswith("#")]
    assert lines[0][:4] == ["P04_T01.c3d", "4", "1", "ok"] and "kinematic" in lines[0][4]
    assert lines[1][:4] == ["P04_T02.c3d", "4", "-", "excluded"] and "P04_T02.c3d" in lines[1][4]

    assert main(["demos", "check", str(out), "--json"]) == 0
    report = json.loads(capsys.readouterr().out)
    assert (report["n_ok"], report["n_excluded"]) == (1, 1)
    assert set(report["trials"][0]) >= {
        "file",
        "participant",
        "rise",
        "status",
        "reason",
        "seat_off_source",
    }

    csv = tmp_path / "angles.csv"
    assert main(["demos", "angles", str(out / "P04_T01.c3d"), "--out", str(csv)]) == 0
    captured = capsys.readouterr()
    assert "GENERATED" in captured.err and captured.out == ""
    table = pd.read_csv(csv)  # as it is: no comment lines, units in the names
    assert list(table.columns) == ["t_s", "ankle_rad", "knee_rad", "hip_rad"]
    sidecar = json.loads((tmp_path / "angles.json").read_text())
    assert (
        sidecar["provenance"]["data"] == "generated"
        and "GENERATED" in sidecar["provenance"]["note"]
    )
    t, q = recording_angles(out / "P04_T01.c3d")
    m = read_c3d(out / "P04_T01.c3d")
    assert table.shape == (m.points.shape[0], 4)
    # 10 significant digits in the file: 1e-9 s and 1e-7 rad are far above that rounding
    np.testing.assert_allclose(table["t_s"], t, atol=1e-9)
    np.testing.assert_allclose(table[["ankle_rad", "knee_rad", "hip_rad"]], q, atol=1e-7)


def test_check_exits_nonzero_without_usable_trial(tmp_path, capsys):
    out = tmp_path / "gen"
    assert (
        main(["demos", "generate", "--out", str(out), "--participants", "1", "--trials", "1"]) == 0
    )
    (out / "P01_T01.c3d").write_bytes(b"")
    assert main(["demos", "check", str(out)]) == 1
    assert "no usable trial" in capsys.readouterr().err


def test_angles_of_a_missing_file(tmp_path, capsys):
    assert (
        main(["demos", "angles", str(tmp_path / "nope.c3d"), "--out", str(tmp_path / "a.csv")]) == 1
    )
    assert "nope.c3d" in capsys.readouterr().err


def test_commands_reading_demonstrations_take_config_and_data(tmp_path, monkeypatch, capsys):
    import rewardlfd.cli.engine as motions
    from rewardlfd.cli import build_parser

    parser = build_parser()
    config = tmp_path / "lab.toml"
    config.write_text('[demos]\nmarker_set = "opencap"\n[demos.labels]\nR_ANK = "RANK"\n')
    for argv in (
        ["demos", "check", "D"],
        ["demos", "angles", "F.trc", "--out", "a.csv"],
        ["rtpm", "D"],
        ["imitate", "--out", "O", "--data", "D"],
        ["innovate", "--out", "O", "--data", "D"],
        ["study", "--out", "O", "--data", "D"],
    ):
        args = parser.parse_args([*argv, "--config", str(config)])
        assert args.config == config
    seen = {}

    def fake_template(folder, rtpm_settings=None, demo_settings=None, human_settings=None):
        seen.update(folder=folder, demo_settings=demo_settings)
        raise SystemExit(7)

    monkeypatch.setattr(motions, "human_template", fake_template)
    with pytest.raises(SystemExit):
        main(["imitate", "--out", str(tmp_path / "o"), "--data", "D", "--config", str(config)])
    assert str(seen["folder"]) == "D"
    assert seen["demo_settings"].marker_set == "opencap"
    assert seen["demo_settings"].labels["R_ANK"] == "RANK"
    assert seen["demo_settings"].labels["L_ANK"] == "L_ankle"  # the rest from the preset
