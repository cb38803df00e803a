"""``rewardlfd run`` end to end on a reduced configuration, its reproducibility and its report."""

from __future__ import annotations

import json
import shutil
import subprocess
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import replace
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from rewardlfd.app import sweep
from rewardlfd.app.cached_types import ALLOWED
from rewardlfd.app.config import load_config
from rewardlfd.app.run import _TABLE, STAGES, _shares, run
from rewardlfd.cli import main
from rewardlfd.mocap import generate_dataset
from rewardlfd.util import cache

pytestmark = pytest.mark.slow  # whole runs of the pipeline

# Small enough for CI (a few seconds of optimisation), large enough that every stage does its
# real work: 8 participants x 3 trials, short DE runs, 3 posture pairs.
REDUCED = """
seed = 3
[rtpm]
n_permutations = 60
sensitivity_states = [15, 35]
sensitivity_steps = [50, 100]
sensitivity_permutations = 30
[identify]
popsize = 8
maxiter = 30
compare_segments = false
profile_points = 5
[engine]
popsize = 6
maxiter = 6
study_pairs = 3
study_maxiter = 3
n_permutations = 60
"""
# SVG is off by default; the run under test writes it too, so both formats are checked
WITH_SVG = "[output]\nsvg = true\n"

OUTPUTS = (
    "summary.json",
    "config.toml",
    "report.html",
    "animation.gif",
    "trajectories/imitation.csv",
    "trajectories/innovation.csv",
    "trajectories/imitation_hoap3.csv",
    "trajectories/innovation_hoap3.csv",
    "trajectories/imitation.json",
    "trajectories/innovation.json",
)
FIGURES = (
    "fig05",
    "fig06",
    "fig07",
    "fig08",
    "fig11",
    "fig12",
    "fig13",
    "fig14",
    "fig15",
    "fig16",
    "fig17",
)


@contextmanager
def _no_dask_cluster(*args: object) -> Iterator[None]:
    raise AssertionError("a default run opens no dask cluster")
    yield


@pytest.fixture(scope="module")
def workspace(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    root = tmp_path_factory.mktemp("pipeline")
    data = generate_dataset(root / "demos", seed=0, n_trials=3)
    config_path = root / "reduced.toml"
    config_path.write_text(REDUCED + WITH_SVG, encoding="utf-8")
    out = root / "out"
    with pytest.MonkeyPatch.context() as patch:
        # the study's searches are tasks of the run's executor: a default run opens no cluster
        patch.setattr(sweep, "open_client", _no_dask_cluster)
        status = main(
            ["run", "--config", str(config_path), "--data", str(data), "--out", str(out), "--quiet"]
        )
    assert status == 0
    return {"root": root, "data": data, "config": config_path, "out": out}


def _without_timings(summary: dict) -> dict:
    return {k: v for k, v in summary.items() if k not in ("timings_s", "cache")}


def test_every_output_is_written(workspace: dict[str, Path]) -> None:
    out = workspace["out"]
    for name in OUTPUTS:
        assert (out / name).is_file() and (out / name).stat().st_size > 0, name
    pngs = sorted(p.name for p in (out / "figures").glob("*.png"))
    for fig in FIGURES:
        assert any(p.startswith(fig) for p in pngs), f"{fig} missing from {pngs}"
        assert any(p.startswith(fig) for p in (x.name for x in (out / "figures").glob("*.svg")))
    # the trajectories read as they are, and their sidecar says the demonstrations are generated
    table = pd.read_csv(out / "trajectories" / "imitation.csv")
    assert {"t_s", "q_knee_rad", "tau_knee_Nm", "zmp_m", "reward"} <= set(table.columns)
    sidecar = json.loads((out / "trajectories" / "imitation.json").read_text())
    assert sidecar["columns"] == list(table.columns)
    assert sidecar["provenance"]["demonstrations"] == "generated"


def test_summary_holds_the_headline_numbers(workspace: dict[str, Path]) -> None:
    summary = json.loads((workspace["out"] / "summary.json").read_text())
    assert summary["demonstrations"]["generated"] is True
    assert summary["demonstrations"]["n_used"] == 24
    # issue 13: n_files counted the participants table too
    assert summary["demonstrations"]["n_files"] == 24
    assert summary["human"]["groups"]["e"] > 0
    assert 0 < summary["human"]["groups"]["p_value"] <= 1
    for name in ("imitation", "innovation"):
        assert isinstance(summary[name]["feasible"], bool)
        assert 0 <= summary[name]["mean_reward"] <= 1
    assert summary["study"]["n_pairs"] == 3
    assert set(summary["timings_s"]) == {*STAGES, "total"}
    times = summary["timings_s"]
    assert all({"wall", "cpu"} <= set(times[name]) for name in (*STAGES, "total"))
    # the identification ran in a worker: its own time is kept beside the run's wait for it
    if summary["identification"]["available"]:
        assert "waited" in times["identify"]
        # the seed the chain came from, the one 'rewardlfd identify --config' uses
        config = load_config(workspace["config"])
        assert summary["identification"]["seed"] == config.identify.seed
    assert "waited" not in times["imitation"]
    trial = summary["demonstrations"]["trials"][0]
    assert trial["seat_off_s"] == trial["onset_s"] + trial["seat_off_after_onset_s"]
    assert summary["seed"] == 3
    # no wall-clock number outside the timings key
    text = json.dumps(_without_timings(summary))
    assert '"seconds"' not in text


def test_the_report_says_the_data_is_generated(workspace: dict[str, Path]) -> None:
    html = (workspace["out"] / "report.html").read_text()
    assert "Generated demonstrations." in html
    assert html.count("data:image/png;base64,") >= len(FIGURES)
    assert "data:image/gif;base64," in html


def test_same_seed_and_config_reproduce_the_summary(workspace: dict[str, Path]) -> None:
    again = workspace["root"] / "again"
    config = load_config(workspace["config"])
    run(config, again, workspace["data"], quiet=True, use_cache=False)
    first = json.loads((workspace["out"] / "summary.json").read_text())
    second = json.loads((again / "summary.json").read_text())
    assert _without_timings(first) == _without_timings(second)


def test_a_rerun_reuses_the_cached_stages(workspace: dict[str, Path]) -> None:
    out = workspace["out"]
    first = json.loads((out / "summary.json").read_text())
    result = run(load_config(workspace["config"]), out, workspace["data"], quiet=True)
    assert all(result.summary["cache"][s] for s in ("ingest", "rtpm", "imitation", "study"))
    assert _without_timings(result.summary) == _without_timings(first)
    # the report's stage table says "cached" rather than the time of loading the cache
    assert '<td class="num">cached</td>' in (out / "report.html").read_text()


def test_a_bad_trial_is_excluded_and_reported(workspace: dict[str, Path]) -> None:
    data = workspace["root"] / "demos-with-bad"
    shutil.copytree(workspace["data"], data)
    (data / "P01_T02.c3d").write_bytes(b"this is not a C3D file")
    out = workspace["root"] / "out-bad"
    config = load_config(workspace["config"]).model_copy(
        update={
            "output": load_config(None).output.model_copy(
                update={"figures": False, "animation": False, "report": False}
            )
        }
    )
    result = run(config, out, data, quiet=True)
    excluded = result.summary["demonstrations"]["excluded"]
    assert [x["file"].endswith("P01_T02.c3d") for x in excluded] == [True]
    assert result.summary["demonstrations"]["n_used"] == 23


def test_the_report_renders_with_its_figures_in_chromium(workspace: dict[str, Path]) -> None:
    browser = shutil.which("chromium") or shutil.which("chromium-browser")
    if browser is None:
        pytest.skip("chromium is not installed (.ci/run installs Debian's package)")
    report = workspace["out"] / "report.html"
    profile = workspace["root"] / "chromium-profile"
    flags = [
        "--headless",
        "--no-sandbox",
        "--disable-gpu",
        "--disable-quic",
        "--no-first-run",
        "--disable-background-networking",
        "--disable-component-update",
        "--disable-sync",
        f"--user-data-dir={profile}",
        "--virtual-time-budget=10000",
    ]
    dom = subprocess.run(
        [browser, *flags, "--dump-dom", report.as_uri()],
        capture_output=True,
        text=True,
        timeout=120,
        check=False,
    ).stdout
    assert 'data-images="' in dom, "the page's load handler did not run"
    total = int(dom.split('data-images="')[1].split('"')[0])
    rendered = int(dom.split('data-images-rendered="')[1].split('"')[0])
    assert total >= len(FIGURES) and rendered == total
    shot = workspace["root"] / "report.png"
    subprocess.run(
        [browser, *flags, "--window-size=1200,1600", f"--screenshot={shot}", report.as_uri()],
        capture_output=True,
        timeout=120,
        check=False,
    )
    assert shot.is_file() and shot.stat().st_size > 20_000


def test_without_the_hoap3_recordings_table1_is_used_and_said(
    workspace: dict[str, Path], tmp_path: Path
) -> None:
    base = load_config(workspace["config"])
    config = base.model_copy(
        update={
            "robot": base.robot.model_copy(update={"hoap3_dir": str(tmp_path / "no-hoap3")}),
            # the Table 1 chain's pairs need more than the reduced 3 generations to find a rise
            "engine": base.engine.model_copy(update={"study_retry_maxiter": 60}),
            "output": base.output.model_copy(
                update={"figures": False, "animation": False, "report": False}
            ),
        }
    )
    result = run(config, tmp_path / "out", workspace["data"], quiet=True)
    summary = result.summary
    assert summary["identification"] == {"available": False}
    assert summary["robot"]["chain"] == "Table 1 of the paper"
    assert summary["robot"]["masses_kg"] == [0.505, 0.5, 3.9]
    assert any("HOAP-3 recordings not found" in n for n in summary["notes"])


# ------------------------------------------------------------------ reliability (issue 13)

QUIET_OUTPUTS = "[output]\nfigures = false\nanimation = false\nreport = false\n"


def _copy_out(workspace: dict[str, Path], name: str) -> Path:
    """A copy of the finished run's folder, cache included (its stages are cache hits)."""
    out = workspace["root"] / name
    shutil.copytree(workspace["out"], out)
    return out


def _config_without_figures(workspace: dict[str, Path]) -> Path:
    path = workspace["root"] / "no-figures.toml"
    path.write_text(REDUCED + QUIET_OUTPUTS, encoding="utf-8")
    return path


def _hashes(folder: Path) -> dict[str, str]:
    import hashlib

    return {
        p.relative_to(folder).as_posix(): hashlib.sha256(p.read_bytes()).hexdigest()
        for p in sorted(folder.rglob("*"))
        if p.is_file() and ".cache" not in p.parts and p.name != ".rewardlfd.lock"
    }


def test_an_interrupted_run_leaves_the_finished_result_untouched(
    workspace: dict[str, Path], monkeypatch: pytest.MonkeyPatch
) -> None:
    # defect 12: an interrupted run used to leave its summary.json beside the older report.html
    import rewardlfd.app.outputs as outputs

    out = _copy_out(workspace, "out-interrupted")
    before = _hashes(out)

    def interrupted(*args: object, **kwargs: object) -> None:
        raise KeyboardInterrupt

    monkeypatch.setattr(outputs, "finish_summary", interrupted)
    config = load_config(_config_without_figures(workspace))
    with pytest.raises(KeyboardInterrupt):
        run(config, out, workspace["data"], quiet=True)
    assert _hashes(out) == before
    assert not list(out.glob(".staging-*"))


def test_a_new_run_replaces_the_whole_previous_result(workspace: dict[str, Path]) -> None:
    out = _copy_out(workspace, "out-replaced")
    killed = out / ".staging-killed"  # what a run killed with SIGKILL leaves behind
    killed.mkdir()
    (killed / "summary.json").write_text("{}")
    (out / ".cache" / ".rtpm-x.npz.1234.rewardlfd.tmp").write_bytes(b"half a cache entry")
    result = run(
        load_config(_config_without_figures(workspace)), out, workspace["data"], quiet=True
    )
    left = set(_hashes(out))
    # the figures, animation and report of the previous run are not left beside the new summary
    assert not any(name.startswith(("figures/", "report", "animation")) for name in left)
    assert {p.relative_to(out).as_posix() for p in result.files} <= left
    assert all(result.summary["cache"][s] for s in ("ingest", "rtpm", "imitation", "study"))
    assert not killed.exists() and not list((out / ".cache").glob(".*.tmp"))


@pytest.mark.parametrize("name", ["lab[/x]", "lab[red]y"])
def test_markup_characters_in_a_data_path_are_printed_as_they_are(
    workspace: dict[str, Path], capsys: pytest.CaptureFixture[str], name: str
) -> None:
    # defect 13: rich.errors.MarkupError, or "lab[red]" printed as "lab"
    data = workspace["root"] / name
    if not data.exists():
        shutil.copytree(workspace["data"], data)
    out = _copy_out(workspace, f"out-markup-{len(name)}")
    config = _config_without_figures(workspace)
    assert main(["run", "--config", str(config), "--data", str(data), "--out", str(out)]) == 0
    assert f"— {data}" in capsys.readouterr().err


def test_a_crafted_or_corrupt_cache_entry_runs_nothing_and_is_recomputed(
    workspace: dict[str, Path], capsys: pytest.CaptureFixture[str]
) -> None:
    # defects 1 and 2, through the run: a crafted ingest entry naming os.system, a corrupt one
    out = _copy_out(workspace, "out-crafted")
    marker = workspace["root"] / "ran-a-shell-command"
    (entry,) = (out / ".cache").glob("ingest-*.npz")
    tree = {"__dc__": "rewardlfd.util.paths:os.system", "fields": {"command": f"touch {marker}"}}
    np.savez(entry, __tree__=np.array(json.dumps({"format": 1, "tree": tree})))
    (rtpm,) = (out / ".cache").glob("rtpm-*.npz")
    rtpm.write_bytes(rtpm.read_bytes()[:100])
    config = _config_without_figures(workspace)
    args = ["run", "--config", str(config), "--data", str(workspace["data"]), "--out", str(out)]
    assert main(args) == 0
    err = capsys.readouterr().err
    assert not marker.exists()
    assert "discarded the cached ingest result" in err and "discarded the cached rtpm" in err
    first = json.loads((workspace["out"] / "summary.json").read_text())
    again = json.loads((out / "summary.json").read_text())
    assert again["cache"]["ingest"] is False and again["cache"]["imitation"] is True
    assert _without_timings(again)["human"] == _without_timings(first)["human"]


def test_a_cached_motion_holding_nan_is_discarded_and_recomputed(
    workspace: dict[str, Path], capsys: pytest.CaptureFixture[str]
) -> None:
    # issue 22, defect 6: a NaN-filled imitation entry gave a LinAlgError downstream
    out = _copy_out(workspace, "out-nan-motion")
    (entry,) = (out / ".cache").glob("imitation-*.npz")
    motion = cache.load(entry, ALLOWED)
    cache.dump(replace(motion, q=np.full_like(motion.q, np.nan)), entry, ALLOWED)
    config = _config_without_figures(workspace)
    args = ["run", "--config", str(config), "--data", str(workspace["data"]), "--out", str(out)]
    assert main(args) == 0
    err = capsys.readouterr().err
    assert "discarded the cached imitation result" in err and "MotionResult.q" in err
    first = json.loads((workspace["out"] / "summary.json").read_text())
    again = json.loads((out / "summary.json").read_text())
    assert again["cache"]["imitation"] is False and again["cache"]["innovation"] is True
    assert _without_timings(again)["imitation"] == _without_timings(first)["imitation"]
    assert np.isfinite(cache.load(entry, ALLOWED).q).all()


def test_bad_output_locations_fail_before_any_work_in_one_line(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    import rewardlfd.mocap
    from rewardlfd.util.outdir import output_lock

    def no_work(*args: object, **kwargs: object) -> None:
        raise AssertionError("no stage may start")

    monkeypatch.setattr(rewardlfd.mocap, "default_dataset", no_work)
    a_file = tmp_path / "summary.txt"
    a_file.write_text("x")
    busy = tmp_path / "busy"
    busy.mkdir()
    cases = [
        (a_file, "summary.txt: output folder: expected a folder"),  # was FileExistsError
        (a_file / "out", "is a file"),  # was NotADirectoryError
        (busy, "in use by process"),  # a second run into a folder in use
    ]
    with output_lock(busy):
        for out, message in cases:
            assert main(["run", "--out", str(out), "--quiet"]) == 1
            err = capsys.readouterr().err
            assert message in err and err.count("\n") == 1, err


def test_an_os_error_of_any_command_is_one_line_naming_the_path(
    capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    import rewardlfd.cli.run

    def disk_full(*args: object, **kwargs: object) -> None:
        raise OSError(28, "No space left on device", "/results/figures/fig05.png")

    monkeypatch.setattr(rewardlfd.cli.run, "run", disk_full)
    assert main(["run", "--quiet"]) == 1
    err = capsys.readouterr().err
    assert err == "rewardlfd: error: /results/figures/fig05.png: No space left on device\n"


def test_version_flag(capsys: pytest.CaptureFixture[str]) -> None:
    from rewardlfd import __version__

    for flag in ("-V", "--version"):
        with pytest.raises(SystemExit) as info:
            main([flag])
        assert info.value.code == 0
        assert capsys.readouterr().out.strip() == f"rewardlfd {__version__}"


def test_a_run_killed_while_publishing_is_completed_by_the_next(
    workspace: dict[str, Path], monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture
) -> None:
    import os

    import rewardlfd.util.outdir as outdir

    out = _copy_out(workspace, "out-publishing")
    config = load_config(_config_without_figures(workspace))
    real_replace = os.replace
    moved: list[str] = []

    def dies_after_two_moves(src: str | Path, dst: str | Path) -> None:
        publishing = ".staging-" in str(src) and ".staging-" not in str(dst)
        if publishing and len(moved) == 2:
            raise KeyboardInterrupt
        if publishing:
            moved.append(str(src))
        real_replace(src, dst)

    monkeypatch.setattr(outdir.os, "replace", dies_after_two_moves)
    with pytest.raises(KeyboardInterrupt):
        run(config, out, workspace["data"], quiet=True)
    monkeypatch.setattr(outdir.os, "replace", real_replace)
    assert not (out / "summary.json").exists() and not (out / "report.html").exists()
    assert list(out.glob(".staging-*")), "the staged result is kept for the next run"
    result = run(config, out, workspace["data"])
    assert "completed the interrupted publication" in capsys.readouterr().err
    assert not list(out.glob(".staging-*"))
    assert (out / "summary.json").is_file() and not (out / "report.html").exists()
    assert {p.relative_to(out).as_posix() for p in result.files} <= set(_hashes(out))


def test_the_stages_are_declared_in_the_order_they_finish_each_after_what_it_needs() -> None:
    names = [stage.name for stage in _TABLE]
    assert tuple(names) == STAGES
    for i, stage in enumerate(_TABLE):
        assert set(stage.needs) <= set(names[:i]), stage.name
    assert [stage.name for stage in _TABLE if stage.background] == [
        "identify",
        "kernel",
        "fullbody",
    ]


@pytest.mark.parametrize(
    ("n_plans", "workers", "runs"), [(37, 2, 4), (37, 3, 21), (2, 2, 4), (5, 1, 2)]
)
def test_the_robot_plans_are_shared_out_in_parts_of_about_equal_simulations(
    n_plans: int, workers: int, runs: int
) -> None:
    shares = _shares(n_plans, workers, runs)
    assert sorted(i for share in shares for i in share) == list(range(n_plans))  # each once
    assert {0, 1} <= set(shares[0])  # imitation and innovation share their scene
    cost = [runs * len(share) + 2 * (0 in share) for share in shares]
    assert len(shares) == min(workers, n_plans - 1)
    assert max(cost) - min(cost) <= runs + 2
