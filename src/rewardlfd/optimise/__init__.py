"""Imitation and innovation of the stand-up: spline, PD simulation, fitness, DE (Sec. 3-4, 5.4, 6).

Notation
--------
===============  ====================================================================
name             meaning (units)
===============  ====================================================================
``q_via``        via point of the desired spline (ankle, knee, hip), shape (3,), rad
``t_via``        its time, s
``r``            robot reward (31) at every simulation sample, shape (n,)
``resampled``    ``r`` resampled to the human RTPM's ``N`` steps, shape (N,)
``r̂``            human-RTPM prediction of ``resampled[1:]`` (9), shape (N - 1,)
``Δq``           innovation perturbation of the imitation via point, shape (3,), rad
===============  ====================================================================

Pipeline of a fitness evaluation (Alg. 2 lines 7-13): clamped cubic spline through seated, via
and standing posture (:mod:`~rewardlfd.optimise._spline`) → PD tracking with saturated torques at
1 kHz → ZMP (16), inverse dynamics (21), reward (31) → resampling → prediction → fitness (10),
(12) or (14) with the limits (11), (13), (15) as a penalty (:mod:`~rewardlfd.optimise._fitness`).
The compiled kernel (:mod:`~rewardlfd.optimise._fast`, numba) evaluates a whole DE population in
one call; the plain reference (:mod:`~rewardlfd.optimise._simulate`) checks every result.
"""

from rewardlfd.optimise._bench import (
    BenchResult,
    CheckBenchResult,
    bench,
    bench_checks,
    bench_problem,
    synthetic_template,
)
from rewardlfd.optimise._fitness import (
    FitnessProblem,
    HumanTemplate,
    KernelInputs,
    KernelLimits,
    KernelObjective,
    KernelPlant,
    KernelResampling,
    KernelReward,
    KernelServo,
    chain_constants,
    make_problem,
    penalised_fitness,
    typicality_term,
)
from rewardlfd.optimise._optimise import (
    MotionResult,
    Verdict,
    Verifier,
    combine,
    default_postures,
    defaults,
    imitate,
    innovate,
    motion_result,
    motion_summary,
    optimise,
    verified_result,
)
from rewardlfd.optimise._outputs import CSV_COLUMNS, load_motion, motion_table, write_motion
from rewardlfd.optimise._settings import EngineSettings
from rewardlfd.optimise._simulate import (
    ChainSimulation,
    Evaluation,
    Margins,
    evaluate_reference,
    evaluate_reference_batch,
    simulate_reference,
    track_reference,
    track_reference_batch,
)
from rewardlfd.optimise._spline import spline_coefficients, spline_evaluate, spline_reference
from rewardlfd.optimise._study import (
    StudyResult,
    acceptable_pair,
    posture_study,
    seat_share_at_rest,
)
from rewardlfd.optimise._warm import KernelStatus, prepare_kernel, prepare_kernel_elsewhere

__all__ = [
    "CSV_COLUMNS",
    "BenchResult",
    "ChainSimulation",
    "CheckBenchResult",
    "EngineSettings",
    "Evaluation",
    "FitnessProblem",
    "HumanTemplate",
    "KernelInputs",
    "KernelLimits",
    "KernelObjective",
    "KernelPlant",
    "KernelResampling",
    "KernelReward",
    "KernelServo",
    "KernelStatus",
    "Margins",
    "MotionResult",
    "StudyResult",
    "Verdict",
    "Verifier",
    "acceptable_pair",
    "bench",
    "bench_checks",
    "bench_problem",
    "chain_constants",
    "combine",
    "default_postures",
    "defaults",
    "evaluate_reference",
    "evaluate_reference_batch",
    "imitate",
    "innovate",
    "load_motion",
    "make_problem",
    "motion_result",
    "motion_summary",
    "motion_table",
    "optimise",
    "penalised_fitness",
    "posture_study",
    "prepare_kernel",
    "prepare_kernel_elsewhere",
    "seat_share_at_rest",
    "simulate_reference",
    "spline_coefficients",
    "spline_evaluate",
    "spline_reference",
    "synthetic_template",
    "track_reference",
    "track_reference_batch",
    "typicality_term",
    "verified_result",
    "write_motion",
]
