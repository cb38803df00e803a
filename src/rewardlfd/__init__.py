"""rewardlfd: a humanoid learns to stand up from human demonstrations in a common reward space.

The package follows the pipeline of González-Fierro et al., *Full-Body Postural Control of a
Humanoid Robot with Both Imitation Learning and Skill Innovation* (IJHR 2014):

============================  ================================================================
subpackage / module           stage
============================  ================================================================
:mod:`rewardlfd.model`        planar 3-link chain: kinematics, dynamics (17-27), ZMP (16)
:mod:`rewardlfd.mocap`        C3D ingest, processing, the generated default dataset
:mod:`rewardlfd.reward`       reward functions (28)-(30) and the total reward (31)-(34)
:mod:`rewardlfd.markov`       reward transition probability matrix (Alg. 1), prediction (4)-(9),
                              comparison (35)-(36)
:mod:`rewardlfd.hoap3`        HOAP-3 log format and robot identification (Sec. 5.1.2)
:mod:`rewardlfd.optimise`       spline, PD simulation, fitness (10)-(14), differential evolution
:mod:`rewardlfd.fullbody`        full-body HOAP-3 in MuJoCo: replay of the recording, execution
                              of every plan
:mod:`rewardlfd.report`       figures, summary and the HTML report
:mod:`rewardlfd.cli`          the ``rewardlfd`` command
============================  ================================================================
"""

from importlib.metadata import PackageNotFoundError, version

try:
    __version__ = version("rewardlfd")
except PackageNotFoundError:  # running from a source tree that was not installed
    __version__ = "0+unknown"

__all__ = ["__version__"]
