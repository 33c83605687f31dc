"""Regime studies: thousands of runs over factors and levels, and what they say.

A study file (:mod:`truthsim.study.design`) names a truth, a vehicle, manoeuvres, observers
and *factors* with levels (speed, target lateral acceleration, road friction, tyres, sensor
noise and bias, observer-model mismatch), as a full grid or a seeded random / Latin-hypercube
sample. Each point runs several seeds (:mod:`truthsim.study.run`); the points run in worker
processes or on Dask (:mod:`truthsim.study.execute`) and are kept durably as they finish, so
a study resumes after a kill (:mod:`truthsim.study.store`). The report
(:mod:`truthsim.study.report_files`) answers "up to which a_y / (μ g) can this observer be
trusted?" with the regime map and breakdown points (:mod:`truthsim.study.analysis`), checks
the filters' covariances by Monte Carlo (:mod:`truthsim.study.monte_carlo_consistency`), and shows
the
mismatch matrix and factor effects.

    from truthsim.study import load_study, run_study, write_report
    result = run_study(load_study("regimes"), out=Path("truthsim-studies/regimes"))
"""

from truthsim.study.design import Study, builtin_studies, load_study, study_from_mapping
from truthsim.study.execute import StudyResult, run_study
from truthsim.study.report_files import write_report

__all__ = [
    "Study",
    "StudyResult",
    "builtin_studies",
    "load_study",
    "run_study",
    "study_from_mapping",
    "write_report",
]
