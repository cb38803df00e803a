"""TRC and force readers, rises and force seat-off on small files the tests write themselves.

The recordings here are a planar 3-link body (shank, thigh, trunk) whose joints are the markers,
moved through sit-to-stand and stand-to-sit transitions of known timing. The readers' and the
segmentation's answers are compared with that timing, not with the code's own output.
"""

from __future__ import annotations

import json
import os
from pathlib import Path

import numpy as np
import pytest

from rewardlfd.cli import main
from rewardlfd.errors import InputError
from rewardlfd.mocap import (
    REQUIRED_ROLES,
    DemoSettings,
    input_files,
    read_forces,
    read_trc,
    recording_angles,
    scan_demonstrations,
    write_c3d,
)

RATE = 100.0
LENGTHS = (0.45, 0.45, 0.50)  # shank, thigh, hip-shoulder (m)
WEIGHT_KG = 70.0
SEATED = np.array([0.30, -1.27, 0.05])  # absolute link angles from the vertical (rad)
STANDING = np.zeros(3)
FLEXED = np.array([0.25, -1.20, 0.80])  # trunk forward just before seat-off


def _smooth(n: int) -> np.ndarray:
    s = np.linspace(0.0, 1.0, n)
    return s**3 * (10 - 15 * s + 6 * s**2)  # minimum jerk 0 -> 1


def _rise(duration_s: float = 1.2) -> np.ndarray:
    """Absolute link angles of one rise: trunk flexion, then extension to standing."""
    n1, n2 = round(0.4 * duration_s * RATE), round(0.6 * duration_s * RATE)
    a = SEATED + np.outer(_smooth(n1), FLEXED - SEATED)
    b = FLEXED + np.outer(_smooth(n2), STANDING - FLEXED)
    return np.vstack([a, b[1:]])


def _hold(posture: np.ndarray, seconds: float) -> np.ndarray:
    return np.repeat(posture[None], max(1, round(seconds * RATE)), axis=0)


def _five_rises(stand_s: float = 0.1, sit_s: float = 0.3) -> tuple[np.ndarray, list[float]]:
    """A five-times sit-to-stand test; returns the angles and each rise's start time (s)."""
    parts, starts, n = [_hold(SEATED, 0.5)], [], 0
    for k in range(5):
        n = sum(p.shape[0] for p in parts)
        starts.append(n / RATE)
        parts += [_rise(), _hold(STANDING, stand_s), _rise()[::-1]]
        parts.append(_hold(SEATED, sit_s if k < 4 else 0.8))
    return np.vstack(parts), starts


def _markers(phi: np.ndarray, heading_rad: float = 0.4) -> np.ndarray:
    """Lab markers (n, 12, 3) of :data:`REQUIRED_ROLES`, Y up, the body facing ``heading``."""
    n = phi.shape[0]
    sag = {"ANK": np.zeros((n, 2))}
    sag["KNE"] = sag["ANK"] + LENGTHS[0] * np.column_stack([np.sin(phi[:, 0]), np.cos(phi[:, 0])])
    sag["TRO"] = sag["KNE"] + LENGTHS[1] * np.column_stack([np.sin(phi[:, 1]), np.cos(phi[:, 1])])
    sag["ACR"] = sag["TRO"] + LENGTHS[2] * np.column_stack([np.sin(phi[:, 2]), np.cos(phi[:, 2])])
    sag["MT1"] = np.tile([0.16, -0.06], (n, 1))
    sag["MT5"] = np.tile([0.14, -0.06], (n, 1))
    fwd = np.array([np.cos(heading_rad), 0.0, -np.sin(heading_rad)])  # horizontal in the lab
    side = np.array([np.sin(heading_rad), 0.0, np.cos(heading_rad)])
    up = np.array([0.0, 1.0, 0.0])
    origin = np.array([0.3, 0.08, -0.2])
    out = np.empty((n, len(REQUIRED_ROLES), 3))
    for k, role in enumerate(REQUIRED_ROLES):
        side_m = -0.1 if role.startswith("R_") else 0.1
        xz = sag[role[2:]]
        out[:, k] = origin + np.outer(xz[:, 0], fwd) + np.outer(xz[:, 1], up) + side_m * side
    return out


def write_trc(
    path: Path,
    labels: tuple[str, ...],
    points_m: np.ndarray,
    units: str = "mm",
    num_frames: int | None = None,
    rate: float = RATE,
) -> Path:
    """Write an OpenSim TRC file as OpenCap does (tab separated, empty trailing field)."""
    scale = {"mm": 1000.0, "m": 1.0}.get(units, 1000.0)
    n, k, _ = points_m.shape
    header = [
        f"PathFileType\t4\t(X/Y/Z)\t{path.name}",
        "DataRate\tCameraRate\tNumFrames\tNumMarkers\tUnits\tOrigDataRate\t"
        "OrigDataStartFrame\tOrigNumFrames",
        f"{rate:g}\t{rate:g}\t{num_frames if num_frames is not None else n}\t{k}\t{units}\t"
        f"{rate:g}\t1\t{n}",
        "Frame#\tTime\t" + "\t\t\t".join(labels) + "\t\t",
        "\t\t" + "\t".join(f"X{i + 1}\tY{i + 1}\tZ{i + 1}" for i in range(k)),
        "",
    ]
    rows = []
    for i in range(n):
        values = [("" if np.isnan(v) else f"{v * scale:.5f}") for v in points_m[i].ravel()]
        rows.append(f"{i + 1}\t{i / rate:.5f}\t" + "\t".join(values) + "\t")
    path.write_text("\n".join(header + rows) + "\n")
    return path


def write_mot(
    path: Path, time: np.ndarray, plates: list[tuple[np.ndarray, np.ndarray]], n_rows=None
) -> Path:
    """Write an OpenSim .mot of plates ``(force (n, 3) N, cop (n, 3) m)``, Y up."""
    names = []
    for k in range(len(plates)):
        p = f"ground_force_{k + 1}"
        names += [f"{p}_v{a}" for a in "xyz"] + [f"{p}_p{a}" for a in "xyz"]
        names += [f"{p}_m{a}" for a in "xyz"]
    columns = [time]
    for force, cop in plates:
        columns += [force, cop, np.zeros_like(force)]
    data = np.column_stack(columns)
    head = [
        path.name,
        f"nColumns={data.shape[1]}",
        f"nRows={n_rows if n_rows is not None else data.shape[0]}",
        "DataType=double",
        "version=3",
        "OpenSimVersion=4.1",
        "endheader",
        "time\t" + "\t".join(names),
    ]
    body = ["\t".join(f"{v:.6g}" for v in row) for row in data]
    path.write_text("\n".join(head + body) + "\n")
    return path


def _feet_forces(
    markers: np.ndarray, weight_n: float, load: np.ndarray
) -> list[tuple[np.ndarray, np.ndarray]]:
    """Right and left plate: each foot carries ``load/2`` (n,) of the weight, COP at the ankle."""
    out = []
    for side in ("R", "L"):
        ankle = markers[:, REQUIRED_ROLES.index(f"{side}_ANK")]
        cop = ankle.copy()
        cop[:, 1] = 0.0
        force = np.zeros_like(ankle)
        force[:, 1] = 0.5 * weight_n * load
        out.append((force, cop))
    return out


@pytest.fixture
def five_rise_folder(tmp_path: Path) -> tuple[Path, list[float], np.ndarray]:
    phi, starts = _five_rises()
    markers = _markers(phi)
    folder = tmp_path / "lab"
    folder.mkdir()
    write_trc(folder / "P01_T01.trc", REQUIRED_ROLES, markers)
    (folder / "participants.csv").write_text(f"id,weight_kg,height_m\n1,{WEIGHT_KG},1.75\n")
    return folder, starts, markers


# ------------------------------------------------------------------------------ TRC reader
def test_trc_units_and_lab_axes_give_the_chain_angles(tmp_path):
    phi = _rise()
    markers = _markers(phi)
    q_true = np.diff(phi, axis=1, prepend=0.0)
    settings = DemoSettings(filter_cutoff_hz=40.0)  # near Nyquist: almost no smoothing
    for units in ("mm", "m"):
        path = write_trc(tmp_path / f"r_{units}.trc", REQUIRED_ROLES, markers, units=units)
        m = read_trc(path)
        assert m.units == units and m.rate_hz == RATE and m.points.shape == markers.shape
        # 5 decimals of mm (or m) in the file: 1e-5 m bounds the rounding of the m file
        np.testing.assert_allclose(m.points, markers, atol=1e-5)
        _, q = recording_angles(path, settings)
        # Y-up lab, heading 0.4 rad: the detected axes give the angles; what is left is the
        # 40 Hz low-pass at the motion's ends (below 1 mrad)
        np.testing.assert_allclose(q, q_true, atol=1e-3)


def test_trc_missing_values_are_nan_and_short_gaps_filled(tmp_path):
    markers = _markers(_five_rises()[0])
    markers[200:205, REQUIRED_ROLES.index("R_KNE")] = np.nan  # 0.05 s, within max_gap_s
    path = write_trc(tmp_path / "P01_T01.trc", REQUIRED_ROLES, markers)
    m = read_trc(path)
    assert np.isnan(m.points[200:205, REQUIRED_ROLES.index("R_KNE")]).all()
    assert np.isfinite(recording_angles(path)[1]).all()


@pytest.mark.parametrize(
    ("edit", "field"),
    [
        (lambda text: "", "empty file"),
        (lambda text: text[: len(text) // 2].rsplit("\n", 1)[0] + "\n", "NumFrames"),
        (lambda text: text.replace("\t600\t12\tmm", "\t900\t12\tmm", 1), "NumFrames"),
        (lambda text: text.replace("\t12\tmm\t", "\t12\t\t", 1), "Units"),
        (lambda text: text.replace("\t12\tmm\t", "\t12\tfurlong\t", 1), "furlong"),
        (lambda text: text.replace("100\t100\t600", "0\t100\t600", 1), "DataRate"),
        (lambda text: "\x00\x01binary" * 50, "TRC"),
    ],
)
def test_bad_trc_files_name_file_and_field(tmp_path, edit, field):
    markers = _markers(_rise())
    markers = np.vstack([markers, np.repeat(markers[-1:], 600 - len(markers), axis=0)])
    good = write_trc(tmp_path / "P01_T01.trc", REQUIRED_ROLES, markers)
    good.write_text(edit(good.read_text()))
    with pytest.raises(InputError, match=field) as info:
        read_trc(good)
    assert "P01_T01.trc" in str(info.value)


# ----------------------------------------------------------------------------- segmentation
def test_five_rises_found_and_sit_downs_never_taken(five_rise_folder):
    folder, starts, _ = five_rise_folder
    demos = scan_demonstrations(folder)
    assert not demos.excluded and [t.rise for t in demos.trials] == [1, 2, 3, 4, 5]
    for trial, start in zip(demos.trials, starts, strict=True):
        # onset within 0.1 s of the rise's true start (the joints move slowly at first)
        assert abs(trial.onset_s - start) < 0.1
        # standing reached 1.2 s after the start, before the 0.1 s stand ends
        assert start + 1.0 < trial.end_s <= start + 1.2 + 0.1 + 1e-9
        assert trial.seat_off_source == "kinematic" and 0 < trial.seat_off < trial.t.size
        # every sample rises: a sit-down would lower the pelvis
        hip_z = trial.markers["R_TRO"][:, 1]
        assert hip_z[-1] - hip_z[0] > 0.25


def test_recording_ending_before_standing_and_without_rise(tmp_path, five_rise_folder):
    folder, starts, markers = five_rise_folder
    cut = round((starts[4] + 0.7) * RATE)  # in the middle of the 5th rise
    write_trc(folder / "P01_T01.trc", REQUIRED_ROLES, markers[:cut])
    sitting = _markers(np.vstack([_hold(STANDING, 0.5), _rise()[::-1], _hold(SEATED, 1.0)]))
    write_trc(folder / "P01_T02.trc", REQUIRED_ROLES, sitting)
    demos = scan_demonstrations(folder)
    assert [(Path(t.file).name, t.rise) for t in demos.trials] == [
        ("P01_T01.trc", k) for k in (1, 2, 3, 4)
    ]
    reasons = {(Path(x.file).name, x.rise): x.reason for x in demos.excluded}
    assert "ends before standing" in reasons[("P01_T01.trc", 5)]
    assert (
        "no rise" in reasons[("P01_T02.trc", None)]
        and "downwards" in reasons[("P01_T02.trc", None)]
    )


# ------------------------------------------------------------------------ forces, seat-off
def _load(phi: np.ndarray, seat_off: int) -> np.ndarray:
    """Feet load (fraction of the weight): 30 % seated, the full weight from ``seat_off``."""
    load = np.full(phi.shape[0], 0.3)
    load[seat_off:] = 1.0
    return load


def test_force_seat_off_and_plates_matched_from_the_ankles(tmp_path, five_rise_folder):
    folder, starts, markers = five_rise_folder
    n = markers.shape[0]
    seat_offs = [round((s + 0.55) * RATE) for s in starts]
    load = np.full(n, 0.3)
    for k, so in enumerate(seat_offs):
        stop = round((starts[k] + 1.2 + 0.1 + 0.6) * RATE)  # seated again mid sit-down
        load[so:stop] = 1.0
    plates = _feet_forces(markers, WEIGHT_KG * 9.81, load)
    t = np.arange(n) / RATE
    write_mot(folder / "P01_T01_grf.mot", t, plates[::-1])  # plate 1 under the LEFT foot
    demos = scan_demonstrations(folder)
    assert len(demos.trials) == 5 and not demos.excluded
    for trial, so, start in zip(demos.trials, seat_offs, starts, strict=True):
        assert trial.seat_off_source == "force"
        assert trial.onset_s + trial.t[trial.seat_off] == pytest.approx(so / RATE)
        grf = trial.grf
        assert grf is not None and grf.plates == ("ground_force_2", "ground_force_1")
        # the right plate carries half the weight at seat-off: matched from the ankles
        assert grf.fz_right[trial.seat_off] == pytest.approx(0.5 * WEIGHT_KG * 9.81)
        # both COPs are at the ankles (x = 0 of the sagittal frame) to the mot's 6 digits
        np.testing.assert_allclose(grf.cop_x, 0.0, atol=1e-5)
        assert abs(trial.onset_s - start) < 0.1
    assert folder / "P01_T01_grf.mot" in input_files(folder)


def test_force_file_other_time_base_is_resampled_or_refused(tmp_path, five_rise_folder):
    folder, _, markers = five_rise_folder
    n = markers.shape[0]
    t = np.arange(n) / RATE
    t_fine = np.arange(round(t[-1] * 1000) + 1) / 1000.0  # 1 kHz plates
    fine = [
        (
            np.column_stack([np.interp(t_fine, t, f[:, j]) for j in range(3)]),
            np.column_stack([np.interp(t_fine, t, c[:, j]) for j in range(3)]),
        )
        for f, c in _feet_forces(markers, WEIGHT_KG * 9.81, np.ones(n))
    ]
    write_mot(folder / "P01_T01_grf.mot", t_fine, fine)
    demos = scan_demonstrations(folder)
    assert len(demos.trials) == 5
    assert any("resampled from" in note and "1000 Hz" in note for note in demos.trials[0].notes)
    short = [(f[: n // 2], c[: n // 2]) for f, c in _feet_forces(markers, 686.7, np.ones(n))]
    write_mot(folder / "P01_T01_grf.mot", t[: n // 2], short)
    (reason,) = [x.reason for x in scan_demonstrations(folder).excluded]
    assert "P01_T01_grf.mot" in reason and "not resampled" in reason


def test_bad_force_files(tmp_path, five_rise_folder):
    folder, _, markers = five_rise_folder
    n = markers.shape[0]
    t = np.arange(n) / RATE
    plates = _feet_forces(markers, 686.7, np.ones(n))
    mot = folder / "P01_T01_grf.mot"
    write_mot(mot, t, plates, n_rows=n + 50)
    with pytest.raises(InputError, match="nRows"):
        read_forces(mot)
    far = [(f, c + np.array([2.0, 0.0, 0.0])) for f, c in plates]  # 2 m away from the feet
    write_mot(mot, t, far)
    (reason,) = [x.reason for x in scan_demonstrations(folder).excluded]
    assert "P01_T01_grf.mot" in reason and "force plates" in reason and "cm from" in reason
    mot.write_text("")
    (reason,) = [x.reason for x in scan_demonstrations(folder).excluded]
    assert "P01_T01_grf.mot" in reason and "empty" in reason
    mot.write_text("time\tfoo\n0\t1\n0.01\t2\n")
    with pytest.raises(InputError, match=r"P01_T01_grf\.mot"):
        read_forces(mot)


# ------------------------------------------------------------------- folders and identities
def test_duplicate_identities_ascii_digits_and_symlinks(tmp_path, five_rise_folder):
    folder = five_rise_folder[0]
    phi = np.vstack([_hold(SEATED, 0.5), _rise(), _hold(STANDING, 0.8)])
    single = _markers(phi)
    labels = REQUIRED_ROLES
    for name in ("P02_T01.c3d", "P02_T01.C3D", "P2_T1.C3D"):
        write_c3d(folder / name, labels, single, RATE)
    write_c3d(folder / "P03_T01.c3d", labels, single, RATE)
    write_c3d(folder / "P０３_T02.c3d", labels, single, RATE)  # full-width digits
    (folder / "participants.csv").write_text(
        "id,weight_kg,height_m\n1,70,1.75\n2,70,1.75\n3,70,1.75\n"
    )
    os.symlink(folder / "missing.trc", folder / "P03_T03.trc")
    os.symlink(folder / "P03_T04.trc", folder / "P03_T04.trc")
    demos = scan_demonstrations(folder)
    reasons = {Path(x.file).name: x.reason for x in demos.excluded}
    assert (
        "duplicate trial identity" in reasons["P02_T01.c3d"]
        and "P2_T1.C3D" in reasons["P02_T01.c3d"]
    )
    assert "duplicate trial identity" in reasons["P2_T1.C3D"]
    assert "duplicate trial identity" in reasons["P02_T01.C3D"]
    assert "ASCII" in reasons["P０３_T02.c3d"]
    assert "broken symbolic link" in reasons["P03_T03.trc"]
    assert "symbolic link loop" in reasons["P03_T04.trc"]
    names = {(Path(t.file).name, t.rise) for t in demos.trials}
    assert ("P03_T01.c3d", 1) in names and len([n for n in names if n[0] == "P01_T01.trc"]) == 5
    listed = {p.name for p in input_files(folder)}
    assert listed == {
        "P01_T01.trc",
        "P02_T01.c3d",
        "P02_T01.C3D",
        "P2_T1.C3D",
        "P03_T01.c3d",
        "P０３_T02.c3d",
        "participants.csv",
    }


@pytest.mark.parametrize(
    ("content", "encoding", "found"),
    [
        ("id,weight_kg,height_m\n1,70,1.75\n", "utf-16", None),
        ("id,weight_kg,height_m,name\n1,70,1.75,Jos\u00e9\n", "latin-1", None),
        ("id,weight_kg,height_m\n1,70,1.75,extra\n", "utf-8", "row 2"),
        ("id,weight_kg,height_m\n\u0663,70,1.75\n", "utf-8", "ASCII"),
    ],
)
def test_participants_encodings_and_extra_fields(
    tmp_path, five_rise_folder, content, encoding, found
):
    folder = five_rise_folder[0]
    (folder / "participants.csv").write_bytes(content.encode(encoding))
    if found is None:
        assert len(scan_demonstrations(folder).trials) == 5
    else:
        with pytest.raises(InputError, match=found) as info:
            scan_demonstrations(folder)
        assert "participants.csv" in str(info.value)


# ------------------------------------------------------------------------ what is wrong
def test_reasons_say_what_is_wrong_with_the_data(tmp_path, five_rise_folder):
    folder, _, markers = five_rise_folder
    bad = markers.copy()
    bad[:, REQUIRED_ROLES.index("L_KNE")] = np.inf
    write_trc(folder / "P01_T02.trc", REQUIRED_ROLES, np.where(np.isinf(bad), np.nan, bad))
    spike = markers.copy()
    spike[300, REQUIRED_ROLES.index("R_TRO"), 1] = 1e12
    write_c3d(folder / "P01_T03.c3d", REQUIRED_ROLES, spike, RATE, units="m")
    inf = markers.copy()
    inf[:, REQUIRED_ROLES.index("R_ACR")] = np.inf
    write_c3d(folder / "P01_T04.c3d", REQUIRED_ROLES, inf, RATE, units="m")
    reasons = {Path(x.file).name: x.reason for x in scan_demonstrations(folder).excluded}
    assert "L_KNE" in reasons["P01_T02.trc"] and "no finite sample" in reasons["P01_T02.trc"]
    assert "R_TRO" in reasons["P01_T03.c3d"] and "spike" in reasons["P01_T03.c3d"]
    assert "3.000 s" in reasons["P01_T03.c3d"]
    assert "R_ACR" in reasons["P01_T04.c3d"] and "UNITS" not in reasons["P01_T04.c3d"]


# -------------------------------------------------------------------------------- CLI, repr
def test_check_and_angles_cli_on_trc_with_config(tmp_path, five_rise_folder, capsys):
    folder = five_rise_folder[0]
    relabelled = folder.parent / "other"
    relabelled.mkdir()
    labels = tuple(role.replace("_", "") for role in REQUIRED_ROLES)  # "RANK", ...
    write_trc(relabelled / "P01_T01.trc", labels, five_rise_folder[2])
    (relabelled / "participants.csv").write_text((folder / "participants.csv").read_text())
    assert main(["demos", "check", str(relabelled)]) == 1
    assert "RANK" not in capsys.readouterr().err
    config = tmp_path / "lab.toml"
    config.write_text(
        "[demos.labels]\n" + "".join(f'{r} = "{r.replace("_", "")}"\n' for r in REQUIRED_ROLES)
    )
    assert main(["demos", "check", str(relabelled), "--config", str(config), "--json"]) == 0
    report = json.loads(capsys.readouterr().out)
    assert report["n_ok"] == 5 and {row["rise"] for row in report["trials"]} == {1, 2, 3, 4, 5}
    out = tmp_path / "q.csv"
    argv = ["demos", "angles", str(relabelled / "P01_T01.trc"), "--out", str(out)]
    assert main([*argv, "--config", str(config)]) == 0
    assert out.read_text().startswith("t_s,ankle_rad,knee_rad,hip_rad\n")


def test_demo_set_repr_and_dataframe(five_rise_folder):
    demos = scan_demonstrations(five_rise_folder[0])
    assert len(repr(demos)) < 300 and "5 usable trials" in repr(demos)
    assert len(repr(demos.trials[0])) < 300
    table = demos.to_dataframe()
    assert list(table["rise"]) == [1, 2, 3, 4, 5] and set(table["status"]) == {"ok"}
    assert (table["seat_off_source"] == "kinematic").all()


# ---------------------------------------------------------------------- C3D force platforms
def _int_parameter(c3d, name: str, values, shape) -> None:
    import ezc3d

    param = ezc3d.ezc3d.Parameter(name, "")
    param.set(
        ezc3d.ezc3d.VecInt([int(v) for v in values]), ezc3d.ezc3d.VecUInt([int(k) for k in shape])
    )
    c3d._storage["parameters"].add_parameter("FORCE_PLATFORM", param)


def _write_c3d_with_plates(
    path: Path, markers_m: np.ndarray, fz: list[np.ndarray], centres_m: list[np.ndarray]
) -> Path:
    """A Z-up C3D (mm) with type-2 platforms centred at ``centres_m``, analogs at 1 kHz."""
    import ezc3d

    c3d = ezc3d.c3d()
    n = markers_m.shape[0]
    c3d["parameters"]["POINT"]["RATE"]["value"] = [RATE]
    c3d["parameters"]["POINT"]["LABELS"]["value"] = list(REQUIRED_ROLES)
    c3d["parameters"]["POINT"]["UNITS"]["value"] = ["mm"]
    points = np.ones((4, markers_m.shape[1], n))
    points[:3] = markers_m.transpose(2, 1, 0) * 1000.0
    c3d["data"]["points"] = points
    per_frame = 10
    c3d["parameters"]["ANALOG"]["RATE"]["value"] = [RATE * per_frame]
    labels, analogs, corners = [], [], []
    for k, (load, centre) in enumerate(zip(fz, centres_m, strict=True)):
        labels += [f"{c}{k + 1}" for c in ("Fx", "Fy", "Fz", "Mx", "My", "Mz")]
        channels = np.zeros((6, n * per_frame))
        channels[2] = np.repeat(load, per_frame)
        analogs.append(channels)
        x, y = 1000.0 * centre[:2]
        corners.append(
            [
                [x + 250, y - 200, 0],
                [x + 250, y + 200, 0],
                [x - 250, y + 200, 0],
                [x - 250, y - 200, 0],
            ]
        )
    c3d["parameters"]["ANALOG"]["LABELS"]["value"] = labels
    c3d["parameters"]["ANALOG"]["UNITS"]["value"] = ["N", "N", "N", "Nmm", "Nmm", "Nmm"] * len(fz)
    c3d["data"]["analogs"] = np.concatenate(analogs)[None]
    _int_parameter(c3d, "USED", [len(fz)], [1])
    _int_parameter(c3d, "TYPE", [2] * len(fz), [len(fz)])
    _int_parameter(c3d, "CHANNEL", range(1, 6 * len(fz) + 1), [6, len(fz)])
    _int_parameter(c3d, "ZERO", [0, 0], [2])
    c3d.add_parameter(
        "FORCE_PLATFORM", "CORNERS", np.array(corners, dtype=float).transpose(2, 1, 0)
    )
    c3d.add_parameter("FORCE_PLATFORM", "ORIGIN", np.zeros((3, len(fz))))
    c3d.write(str(path))
    return path


def test_c3d_force_platforms_through_ezc3d(tmp_path, five_rise_folder):
    folder, starts, markers_y_up = five_rise_folder
    (folder / "P01_T01.trc").unlink()
    markers = markers_y_up[..., [0, 2, 1]] * np.array([1.0, -1.0, 1.0])  # a Z-up lab
    n = markers.shape[0]
    load = np.full(n, 0.3)
    seat_offs = [round((s + 0.6) * RATE) for s in starts]
    for k, so in enumerate(seat_offs):
        load[so : round((starts[k] + 1.9) * RATE)] = 1.0
    half = 0.5 * WEIGHT_KG * 9.81 * load
    feet = [np.median(markers[:, REQUIRED_ROLES.index(f"{s}_ANK")], axis=0) for s in ("L", "R")]
    _write_c3d_with_plates(folder / "P01_T01.c3d", markers, [half, half], feet)
    demos = scan_demonstrations(folder)
    assert not demos.excluded and len(demos.trials) == 5
    for trial, so in zip(demos.trials, seat_offs, strict=True):
        assert trial.seat_off_source == "force"
        assert trial.onset_s + trial.t[trial.seat_off] == pytest.approx(so / RATE)
        # plate 1 is under the left foot, found from the ankle markers
        assert trial.grf.plates == ("platform_2", "platform_1")
        # each plate's centre of pressure is at its ankle (x = 0), to float32 storage
        np.testing.assert_allclose(trial.grf.cop_x_right, 0.0, atol=1e-4)


@pytest.mark.parametrize("bad", [np.nan, np.inf, 1e30])
def test_c3d_platform_forces_that_are_not_finite_or_absurd_exclude_the_trial(
    tmp_path, five_rise_folder, bad
):
    folder, _, markers_y_up = five_rise_folder
    (folder / "P01_T01.trc").unlink()
    markers = markers_y_up[..., [0, 2, 1]] * np.array([1.0, -1.0, 1.0])  # a Z-up lab
    half = np.full(markers.shape[0], 0.5 * WEIGHT_KG * 9.81)
    broken = half.copy()
    broken[200] = bad
    feet = [np.median(markers[:, REQUIRED_ROLES.index(f"{s}_ANK")], axis=0) for s in ("L", "R")]
    _write_c3d_with_plates(folder / "P01_T01.c3d", markers, [half, broken], feet)
    demos = scan_demonstrations(folder)
    assert not demos.trials
    (reason,) = [x.reason for x in demos.excluded]
    assert "P01_T01.c3d" in reason and "platform_2 force" in reason and "newtons" in reason


def test_a_marker_label_on_two_columns_excludes_the_trial_naming_it(tmp_path, five_rise_folder):
    folder, _, markers = five_rise_folder
    twice = np.concatenate([markers, markers[:, [REQUIRED_ROLES.index("R_KNE")]] + 0.05], axis=1)
    write_trc(folder / "P01_T02.trc", (*REQUIRED_ROLES, "R_KNE"), twice)
    demos = scan_demonstrations(folder)
    assert {Path(t.file).name for t in demos.trials} == {"P01_T01.trc"}
    (reason,) = [x.reason for x in demos.excluded]
    assert "P01_T02.trc" in reason and "R_KNE" in reason and "2 columns" in reason


@pytest.mark.slow
def test_coordinates_beyond_any_lab_are_a_units_error_not_invisible_markers(
    tmp_path, five_rise_folder
):
    folder, _, markers = five_rise_folder
    write_trc(folder / "P01_T02.trc", REQUIRED_ROLES, markers * 1e300)
    reasons = {Path(x.file).name: x.reason for x in scan_demonstrations(folder).excluded}
    assert "never visible" not in reasons["P01_T02.trc"]
    assert "Units" in reasons["P01_T02.trc"] and "coordinates up to" in reasons["P01_T02.trc"]
