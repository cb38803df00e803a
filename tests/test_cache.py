"""Stage caches round-trip results without pickle and refuse foreign classes."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from rewardlfd.cache import cache_key, cached, dump, load
from rewardlfd.model import Chain, hoap3_limits


def test_round_trip_of_a_result_tree(tmp_path: Path) -> None:
    chain = Chain((1.0, 2.0, 3.0), (0.1, 0.2, 0.3), inertias=(0.01, 0.0, 0.02))
    obj = {
        "chain": chain,
        "limits": hoap3_limits(),
        "arrays": (np.arange(6.0).reshape(2, 3), np.array([True, False])),
        7: [1, None, float("inf"), "text", Path("a/b")],
    }
    dump(obj, tmp_path / "r.npz")
    back = load(tmp_path / "r.npz")
    assert back["chain"] == chain
    assert back["limits"] == hoap3_limits()
    np.testing.assert_array_equal(back["arrays"][0], obj["arrays"][0])
    assert back["arrays"][1].dtype == bool
    assert back[7] == [1, None, float("inf"), "text", Path("a/b")]


def test_foreign_classes_are_refused(tmp_path: Path) -> None:
    header = {"format": 1, "tree": {"__dc__": "os:system", "fields": {}}}
    np.savez(tmp_path / "evil.npz", __tree__=np.array(json.dumps(header)))
    with pytest.raises(ValueError, match="outside rewardlfd"):
        load(tmp_path / "evil.npz")


def test_cached_computes_once_per_key(tmp_path: Path) -> None:
    calls = []

    def compute() -> dict:
        calls.append(1)
        return {"x": np.ones(3)}

    key = cache_key({"a": 1}, "upstream")
    first, hit1 = cached(tmp_path, "stage", key, compute)
    second, hit2 = cached(tmp_path, "stage", key, compute)
    assert (hit1, hit2) == (False, True)
    assert len(calls) == 1
    np.testing.assert_array_equal(first["x"], second["x"])
    _, hit3 = cached(tmp_path, "stage", cache_key({"a": 2}, "upstream"), compute)
    assert not hit3 and len(calls) == 2


def test_a_corrupt_cache_file_is_recomputed(tmp_path: Path) -> None:
    key = cache_key("k")
    (tmp_path / f"stage-{key}.npz").write_bytes(b"not a zip file")
    result, hit = cached(tmp_path, "stage", key, lambda: (1, 2))
    assert result == (1, 2) and not hit
    assert load(tmp_path / f"stage-{key}.npz") == (1, 2)


def test_write_table_is_read_by_pandas_as_it_is(tmp_path) -> None:
    import json

    import numpy as np
    import pytest

    from rewardlfd.io import write_table

    pd = pytest.importorskip("pandas")
    data = np.arange(6.0).reshape(3, 2) / 7.0
    csv, meta = write_table(tmp_path / "t.csv", ["t_s", "zmp_m"], data, {"generated": True})
    frame = pd.read_csv(csv)
    assert list(frame.columns) == ["t_s", "zmp_m"]
    np.testing.assert_allclose(frame.to_numpy(), data, rtol=1e-9)  # %.10g keeps 10 digits
    assert json.loads(meta.read_text())["provenance"] == {"generated": True}
    with pytest.raises(ValueError, match="shape"):
        write_table(tmp_path / "u.csv", ["a"], data)
