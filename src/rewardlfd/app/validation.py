"""``rewardlfd objective check``: the objective validated on a folder of demonstrations."""

from __future__ import annotations

from pathlib import Path

from rewardlfd.app.config import RunConfig
from rewardlfd.evaluation import ObjectiveSettings, ObjectiveValidation, validate_objective
from rewardlfd.mocap import default_dataset, load_demonstrations

__all__ = ["demonstrations_folder", "validate_folder"]


def demonstrations_folder(config: RunConfig, folder: str | Path | None = None) -> Path:
    """Return the demonstrations a command reads: ``folder``, the configuration's, or generated.

    Parameters
    ----------
    config : RunConfig
        Its ``data`` section (folder, cache folder, generator seed).
    folder : str or Path, optional
        A folder given on the command line (``--data``); it wins.

    Returns
    -------
    Path
        The folder; the generated default dataset (written on demand into the cache) when
        neither names one.
    """
    if folder is not None:
        return Path(folder)
    if config.data.folder:
        return Path(config.data.folder)
    return default_dataset(config.data.cache_dir or None, seed=config.data.generator_seed)


def validate_folder(
    folder: str | Path | None = None,
    config: RunConfig | None = None,
    settings: ObjectiveSettings | None = None,
) -> ObjectiveValidation:
    """Load demonstrations and validate the objective on them.

    Parameters
    ----------
    folder : str or Path, optional
        Demonstrations folder (:func:`rewardlfd.mocap.load_demonstrations`); default the
        configuration's ``data.folder``, else the generated default dataset.
    config : RunConfig, optional
        Demonstration processing, RTPM and data settings (default configuration).
    settings : ObjectiveSettings, optional
        Horizons, motions and fitness form.

    Returns
    -------
    ObjectiveValidation
        As :func:`rewardlfd.evaluation.validate_objective`.
    """
    cfg = RunConfig() if config is None else config
    demos = load_demonstrations(demonstrations_folder(cfg, folder), cfg.demos)
    return validate_objective(
        demos, cfg.rtpm, cfg.objective if settings is None else settings, cfg.human, cfg.engine
    )
