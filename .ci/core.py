"""The core install (no extras) reads, checks and runs on the shared real recordings.

A fresh virtual environment gets ``pip install .`` alone: numpy, scipy, ezc3d, numba, matplotlib,
pydantic, rich (and two small helpers). In it, ``rewardlfd demos check``, ``rewardlfd rtpm`` and
``rewardlfd run`` must succeed on the OpenCap recordings of ``../shared/data/opencap``; the run's
full-body stage is skipped with one line naming the ``fullbody`` extra. Without the shared data
the script says so and passes (as the tests that need it skip).
"""

from __future__ import annotations

import os
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SHARED = ROOT.parent / "shared" / "data"
# The same folder the tests build (tests/test_demos_opencap.py): participant 2 without forces,
# participant 4 with its force plates; masses and heights from the data's README.
LINKS = {
    "P02_T01.trc": "subject2_STS1.trc",
    "P04_T01.trc": "subject4_STSweakLegs1.trc",
    "P04_T01_grf.mot": "subject4_STSweakLegs1_grf.mot",
}
PARTICIPANTS = "id,weight_kg,height_m\n2,78.2,1.91\n4,62.6,1.68\n"
EXTRAS = ("mujoco", "distributed", "pandas", "pyarrow", "movement_primitives")


def _run(args: list[str], **kwargs: object) -> subprocess.CompletedProcess[str]:
    print("core:", " ".join(args), flush=True)
    result = subprocess.run(args, capture_output=True, text=True, check=False, **kwargs)  # type: ignore[call-overload]
    if result.returncode != 0:
        print(result.stdout, result.stderr, sep="\n")
        raise SystemExit(f"core: {args[0]} exited with {result.returncode}")
    return result


def main() -> int:
    """Install the core into a fresh venv and run the three commands; return 0 when all pass."""
    opencap = SHARED / "opencap"
    if not all((opencap / name).is_file() for name in LINKS.values()):
        print(f"core: the OpenCap recordings are not in {opencap}: nothing to run")
        return 0
    with tempfile.TemporaryDirectory(prefix="rewardlfd-core-") as tmp:
        venv = Path(tmp) / "venv"
        subprocess.run([sys.executable, "-m", "venv", str(venv)], check=True)
        python = str(venv / "bin" / "python")
        _run([python, "-m", "pip", "install", "-q", str(ROOT)])
        probe = "import importlib.util as u; print([m for m in %r if u.find_spec(m)])" % (EXTRAS,)
        present = _run([python, "-c", probe]).stdout.strip()
        if present != "[]":
            raise SystemExit(f"core: the core install brought extras along: {present}")
        data = Path(tmp) / "lab"
        data.mkdir()
        for link, name in LINKS.items():
            (data / link).symlink_to(opencap / name)
        (data / "participants.csv").write_text(PARTICIPANTS, encoding="utf-8")
        tool = str(venv / "bin" / "rewardlfd")
        env = {**os.environ, "REWARDLFD_HOAP3_DIR": str(SHARED / "hoap3")}
        _run([tool, "demos", "check", "--data", str(data)], cwd=tmp, env=env)
        _run([tool, "rtpm", "--data", str(data), "--out", str(Path(tmp) / "rtpm")], cwd=tmp, env=env)
        run = _run([tool, "run", "--data", str(data), "--out", str(Path(tmp) / "run")], cwd=tmp, env=env)
        text = run.stdout + run.stderr
        if "'fullbody' extra" not in text:
            print(text)
            raise SystemExit("core: the run did not say that the full-body stage needs 'fullbody'")
        if not (Path(tmp) / "run" / "summary.json").is_file():
            raise SystemExit("core: the run wrote no summary.json")
        print("core: demos check, rtpm and run passed without any extra")
    return 0


if __name__ == "__main__":
    sys.exit(main())
