"""Observers: estimate vehicle states and tyre parameters from onboard signals alone.

What an observer is lives here, at the top: the base class and its run record
(:mod:`observers.base`), the generic EKF and UKF cycles a filter subclasses
(:mod:`observers.ekf`, :mod:`observers.ukf`), the single-track model they share with the
compiled kernels (:mod:`observers.model`, :mod:`observers.zoh`) and the registry of installed
observers (:mod:`observers.installed`). The roles, each a sub-package:

* :mod:`observers.logs`: reading and checking a log (imports no estimator);
* :mod:`observers.kernels`: the numba-compiled models and cycles (no estimator class);
* :mod:`observers.truth_free`: what a run says without truth (consistency, divergence);
* :mod:`observers.estimators`: the built-in filters, the smoother, runs over gaps and many logs.

Nothing here imports simulator code: an observer takes plain parameters
(:class:`~observers.model.SingleTrackParameters`) and a log of signals, so it runs the same
on a simulated run and on a real car's log.
"""
