"""Stage caches round-trip results without pickle and refuse foreign classes."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from rewardlfd.app.cached_types import ALLOWED
from rewardlfd.model import Chain, hoap3_limits
from rewardlfd.util.cache import CacheError, cache_key, cached, dump, load


def test_round_trip_of_a_result_tree(tmp_path: Path) -> None:
    chain = Chain((1.0, 2.0, 3.0), (0.1, 0.2, 0.3), inertias=(0.01, 0.0, 0.02))
    obj = {
        "chain": chain,
        "limits": hoap3_limits(),
        "arrays": (np.arange(6.0).reshape(2, 3), np.array([True, False])),
        7: [1, None, float("inf"), "text", Path("a/b")],
    }
    dump(obj, tmp_path / "r.npz", ALLOWED)
    back = load(tmp_path / "r.npz", ALLOWED)
    assert back["chain"] == chain
    assert back["limits"] == hoap3_limits()
    np.testing.assert_array_equal(back["arrays"][0], obj["arrays"][0])
    assert back["arrays"][1].dtype == bool
    assert back[7] == [1, None, float("inf"), "text", Path("a/b")]


def _crafted(path: Path, tree: object) -> Path:
    np.savez(path, __tree__=np.array(json.dumps({"format": 1, "tree": tree})))
    return path


@pytest.mark.parametrize(
    "ref",
    [
        "os:system",
        # defect 1 of issue 13: any attribute of a rewardlfd module used to be followed
        "rewardlfd.util.paths:os.system",
        "rewardlfd.util.cache:dump",
        "rewardlfd.mocap:generate_dataset",
    ],
)
def test_a_cache_file_naming_anything_but_a_result_type_runs_nothing(
    tmp_path: Path, ref: str
) -> None:
    marker = tmp_path / "ran"
    evil = _crafted(
        tmp_path / "evil.npz", {"__dc__": ref, "fields": {"command": f"touch {marker}"}}
    )
    with pytest.raises(CacheError, match="not one of the project's result types"):
        load(evil, ALLOWED)
    assert not marker.exists()
    pm = _crafted(tmp_path / "pm.npz", {"__pm__": ref, "data": {}})
    with pytest.raises(CacheError):
        load(pm, ALLOWED)


def test_a_settings_model_cannot_be_rebuilt_as_a_dataclass_node(tmp_path: Path) -> None:
    from rewardlfd.optimise import EngineSettings

    ref = f"{EngineSettings.__module__}:{EngineSettings.__qualname__}"
    with pytest.raises(CacheError, match="wrong kind"):
        load(_crafted(tmp_path / "x.npz", {"__dc__": ref, "fields": {}}), ALLOWED)


def _valid_entry(folder: Path, stage: str, key: str) -> Path:
    return dump(Chain((1.0, 2.0, 3.0), (0.1, 0.2, 0.3)), folder / f"{stage}-{key}.npz", ALLOWED)


def _truncate(path: Path) -> None:
    data = path.read_bytes()
    path.write_bytes(data[: len(data) // 2])


def _flip_byte(path: Path) -> None:
    data = bytearray(path.read_bytes())
    data[len(data) // 2] ^= 0xFF
    path.write_bytes(bytes(data))


def _zero_bytes(path: Path) -> None:
    path.write_bytes(b"")


def _directory(path: Path) -> None:
    path.unlink()
    path.mkdir()
    (path / "inner").write_text("x")


def _scalar(path: Path) -> None:
    _crafted(path, 3.5)


def _other_stage(path: Path) -> None:
    dump({"x": np.ones(2)}, path, ALLOWED)


def _foreign(path: Path) -> None:
    _crafted(path, {"__dc__": "rewardlfd.util.paths:os.system", "fields": {"command": "true"}})


@pytest.mark.parametrize(
    "damage",
    [_truncate, _flip_byte, _zero_bytes, _directory, _scalar, _other_stage, _foreign],
)
def test_a_damaged_or_mismatching_entry_is_discarded_with_a_note_and_recomputed(
    tmp_path: Path, damage
) -> None:
    # defect 2 of issue 13: these gave BadZipFile/EOFError/AttributeError/IsADirectoryError
    key = cache_key("k")
    path = _valid_entry(tmp_path, "stage", key)
    damage(path)
    notes: list[str] = []
    fresh = Chain((2.0, 2.0, 2.0), (0.2, 0.2, 0.2))
    result, hit = cached(
        tmp_path, "stage", key, lambda: fresh, Chain, note=notes.append, allowed=ALLOWED
    )
    assert result == fresh and not hit
    if damage is not _directory:  # a folder is not a cache entry: removed without reading
        assert len(notes) == 1 and "discarded" in notes[0] and str(path) in notes[0]
    again, hit = cached(
        tmp_path, "stage", key, lambda: None, Chain, note=notes.append, allowed=ALLOWED
    )
    assert again == fresh and hit  # the repaired entry is used next time


def test_refresh_recomputes_and_repairs_the_entry(tmp_path: Path) -> None:
    key = cache_key("k")
    path = _valid_entry(tmp_path, "stage", key)
    _flip_byte(path)
    fresh = Chain((2.0, 2.0, 2.0), (0.2, 0.2, 0.2))
    result, hit = cached(
        tmp_path, "stage", key, lambda: fresh, Chain, refresh=True, allowed=ALLOWED
    )
    assert result == fresh and not hit
    assert load(path, ALLOWED) == fresh


def test_cached_computes_once_per_key(tmp_path: Path) -> None:
    calls = []

    def compute() -> dict:
        calls.append(1)
        return {"x": np.ones(3)}

    key = cache_key({"a": 1}, "upstream")
    first, hit1 = cached(tmp_path, "stage", key, compute, allowed=ALLOWED)
    second, hit2 = cached(tmp_path, "stage", key, compute, allowed=ALLOWED)
    assert (hit1, hit2) == (False, True)
    assert len(calls) == 1
    np.testing.assert_array_equal(first["x"], second["x"])
    _, hit3 = cached(tmp_path, "stage", cache_key({"a": 2}, "upstream"), compute, allowed=ALLOWED)
    assert not hit3 and len(calls) == 2


def test_a_corrupt_cache_file_is_recomputed(tmp_path: Path) -> None:
    key = cache_key("k")
    (tmp_path / f"stage-{key}.npz").write_bytes(b"not a zip file")
    result, hit = cached(tmp_path, "stage", key, lambda: (1, 2), allowed=ALLOWED)
    assert result == (1, 2) and not hit
    assert load(tmp_path / f"stage-{key}.npz", ALLOWED) == (1, 2)


def test_write_table_is_read_by_pandas_as_it_is(tmp_path) -> None:
    import json

    import numpy as np
    import pytest

    from rewardlfd.util.io import write_table

    pd = pytest.importorskip("pandas")
    data = np.arange(6.0).reshape(3, 2) / 7.0
    csv, meta = write_table(tmp_path / "t.csv", ["t_s", "zmp_m"], data, {"generated": True})
    frame = pd.read_csv(csv)
    assert list(frame.columns) == ["t_s", "zmp_m"]
    np.testing.assert_allclose(frame.to_numpy(), data, rtol=1e-9)  # %.10g keeps 10 digits
    assert json.loads(meta.read_text())["provenance"] == {"generated": True}
    with pytest.raises(ValueError, match="shape"):
        write_table(tmp_path / "u.csv", ["a"], data)


def test_a_class_outside_the_allow_list_is_not_written(tmp_path: Path) -> None:
    from dataclasses import dataclass

    @dataclass(frozen=True)
    class Foreign:
        x: int

    with pytest.raises(TypeError, match=r"not an allowed class"):
        dump({"a": Foreign(1)}, tmp_path / "f.npz", ALLOWED)
    assert not (tmp_path / "f.npz").exists()


def test_a_result_that_cannot_be_cached_is_returned_with_a_note(tmp_path: Path) -> None:
    notes: list[str] = []
    result, hit = cached(
        tmp_path,
        "stage",
        cache_key("k"),
        lambda: {"x": object()},
        allowed=ALLOWED,
        note=notes.append,
    )
    assert not hit and set(result) == {"x"}
    assert notes == ["the stage result was not cached: cannot cache a value of type object"]
    assert not list(tmp_path.iterdir())
