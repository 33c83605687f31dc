"""What an observer's run says without any truth: its NIS against the χ² band and the
excitation of its parameters (:mod:`~observers.truth_free.consistency`), and the divergence
rules that tell when a run stopped being an estimate (:mod:`~observers.truth_free.divergence`).

These read only a finished :class:`~observers.base.ObserverRun` and the observer's vehicle
parameters, so they judge any observer, a plug-in too, on a simulated or a real log.
"""
