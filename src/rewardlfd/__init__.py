"""rewardlfd: a humanoid learns to stand up from human demonstrations in a common reward space.

The package follows the pipeline of González-Fierro et al., *Full-Body Postural Control of a
Humanoid Robot with Both Imitation Learning and Skill Innovation* (IJHR 2014):

==============================  ==============================================================
layer (top to bottom)           what lives there
==============================  ==============================================================
:mod:`rewardlfd.cli`            the ``rewardlfd`` command (argparse only)
:mod:`rewardlfd.app`            the application: the run's stages, configuration, output
                                files, ``execute``, sweeps; the only layer that joins the
                                optimiser with the full-body robot and with the report
:mod:`rewardlfd.report`         figures, the animation and the HTML report
:mod:`rewardlfd.evaluation`     the objective validated against held-out humans, baselines,
                                the imitation-innovation front (14)
:mod:`rewardlfd.optimise`       spline, PD simulation, fitness (10)-(14), the compiled kernel
                                and its reference, differential evolution, the posture study
:mod:`rewardlfd.fullbody`       the full-body HOAP-3 in MuJoCo: replay of the recording,
                                execution of every plan
:mod:`rewardlfd.trajectory`     the trajectory file format (columns, writers, the plan's ZMP)
:mod:`rewardlfd.hoap3`          the HOAP-3 log format and its chain's identification (5.1.2)
:mod:`rewardlfd.human`          the human side: segment model, ZMP, rewards, the human RTPM
:mod:`rewardlfd.markov`         RTPM (Alg. 1), prediction (4)-(9), comparison (35)-(36)
:mod:`rewardlfd.reward`         reward functions (28)-(30) and the total reward (31)-(34)
:mod:`rewardlfd.mocap`          C3D/TRC/force ingest, processing, the generated default dataset
:mod:`rewardlfd.model`          planar 3-link chain: kinematics, dynamics (17-27), ZMP (16)
:mod:`rewardlfd.util`           atomic files, the stage cache, the output folder, extras, jobs
==============================  ==============================================================

A layer imports only the layers below it (``.importlinter`` in the repository, checked in CI).
"""

from importlib.metadata import PackageNotFoundError, version

try:
    __version__ = version("rewardlfd")
except PackageNotFoundError:  # running from a source tree that was not installed
    __version__ = "0+unknown"

__all__ = ["__version__"]
