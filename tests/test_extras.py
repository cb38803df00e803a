"""Optional dependencies: one line naming the extra when it is missing, the rest still works."""

from __future__ import annotations

import pickle
import sys

import numpy as np
import pytest

from rewardlfd.util.extras import MissingExtra, require


def _hide(monkeypatch, *modules: str) -> None:
    """Make ``modules`` (and their submodules) unimportable, as if they were not installed."""
    for name in list(sys.modules):
        if any(name == m or name.startswith(m + ".") for m in modules):
            monkeypatch.delitem(sys.modules, name)
    for m in modules:
        monkeypatch.setitem(sys.modules, m, None)


def test_message_is_one_line_and_pickles():
    exc = MissingExtra("mujoco", "fullbody", "the full-body check")
    assert str(exc) == (
        "the full-body check needs the 'fullbody' extra: pip install 'rewardlfd[fullbody]'"
    )
    again = pickle.loads(pickle.dumps(exc))
    assert type(again) is MissingExtra and str(again) == str(exc)
    assert (again.module, again.extra, again.what) == ("mujoco", "fullbody", "the full-body check")
    assert isinstance(exc, ImportError)


def test_require_imports_or_names_the_extra(monkeypatch):
    assert require("json", "sweep", "x").__name__ == "json"
    with pytest.raises(MissingExtra, match=r"pip install 'rewardlfd\[sweep\]'") as info:
        require("rewardlfd_no_such_module", "sweep", "a sweep")
    assert "\n" not in str(info.value) and str(info.value).startswith("a sweep needs")
    _hide(monkeypatch, "mujoco")
    with pytest.raises(MissingExtra, match="fullbody"):
        require("mujoco.rollout", "fullbody", "the batched simulation")


def test_an_installed_module_with_a_missing_dependency_is_not_an_extra(tmp_path, monkeypatch):
    (tmp_path / "rewardlfd_broken_mod.py").write_text("import rewardlfd_absent_dependency\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    with pytest.raises(ModuleNotFoundError) as info:
        require("rewardlfd_broken_mod", "sweep", "x")
    assert not isinstance(info.value, MissingExtra)


def test_import_mujoco_without_mujoco(monkeypatch):
    from rewardlfd.fullbody._gl import import_mujoco

    _hide(monkeypatch, "mujoco")
    with pytest.raises(MissingExtra, match=r"rewardlfd\[fullbody\]"):
        import_mujoco()


def test_sweep_and_client_without_dask(monkeypatch, tmp_path):
    from rewardlfd.app import sweep

    _hide(monkeypatch, "distributed")
    with pytest.raises(MissingExtra, match=r"rewardlfd\[sweep\]"), sweep.open_client():
        pass
    with pytest.raises(MissingExtra, match=r"rewardlfd\[sweep\]"):
        sweep.map_tasks(abs, [1, 2])


def test_cli_prints_the_line_and_exits_2(monkeypatch, capsys):
    from rewardlfd import cli

    def handler(args):
        raise MissingExtra("distributed", "sweep", "rewardlfd sweep")

    parser = cli.build_parser()

    real = parser.parse_known_args

    def parse(argv=None):
        args, unknown = real(argv)
        args.handler = handler
        return args, unknown

    monkeypatch.setattr(parser, "parse_known_args", parse)
    monkeypatch.setattr(cli, "build_parser", lambda: parser)
    assert cli.main(["demos", "check", "--data", "."]) == 2
    err = capsys.readouterr().err
    assert err == (
        "rewardlfd: error: rewardlfd sweep needs the 'sweep' extra: "
        "pip install 'rewardlfd[sweep]'\n"
    )


def test_dmp_baseline_left_out_with_a_note(monkeypatch):
    from rewardlfd.evaluation import _baselines as bl
    from rewardlfd.model import hoap3_limits, hoap3_table1
    from rewardlfd.optimise import EngineSettings, default_postures, synthetic_template

    _hide(monkeypatch, "movement_primitives")
    q0, q_end = default_postures()
    trials = [np.linspace(q0, q_end, 50 + 10 * i) for i in range(3)]
    with pytest.raises(MissingExtra, match=r"the DMP baseline needs the 'baselines' extra"):
        bl.dmp_trajectory(trials, q0, q_end, np.linspace(0.0, 1.0, 11))
    # the rows themselves are scored elsewhere: only which methods are built is checked here
    scored: list[str] = []

    def batch(problem, desired):
        return [object() for _ in desired]

    def from_evaluation(name, problem, ev, tol):
        scored.append(name)
        return name

    monkeypatch.setattr(bl, "evaluate_desired_batch", batch)
    monkeypatch.setattr(bl, "row_from_evaluation", from_evaluation)
    monkeypatch.setattr(bl, "row_from_motion", lambda name, *a: name)
    notes: list[str] = []
    rows = bl.baseline_rows(
        trials, synthetic_template(), EngineSettings(), hoap3_table1(), hoap3_limits(),
        q0, q_end, None, None, None, None, notes,
    )  # fmt: skip
    assert rows == ("retargeting", "reward_only", "imitation", "innovation")
    assert notes == [
        "dmp baseline skipped: the DMP baseline needs the 'baselines' extra: "
        "pip install 'rewardlfd[baselines]'"
    ]
