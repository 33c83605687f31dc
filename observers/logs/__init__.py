"""Log reading and checking: the log format (:mod:`~observers.logs.tables`), real logs in any
format through a channel map (:mod:`~observers.logs.channels`, :mod:`~observers.logs.sources`,
:mod:`~observers.logs.ros_bags`), resampling onto one grid with gaps marked
(:mod:`~observers.logs.resample`) and the plausibility checks of the signals
(:mod:`~observers.logs.plausibility`).

Nothing here imports an estimator or simulator code: a log is read and checked before any
observer is chosen.
"""
