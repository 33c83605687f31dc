"""The estimators: the built-in observers (the EKFs, the UKFs, the learned sideslip
regressor), the RTS smoother, and the ways to run an observer over a log with gaps or over
many logs at once.

Each filter subclasses the generic cycle of :mod:`observers.ekf` or :mod:`observers.ukf` and
declares its compiled model (:mod:`observers.kernels`). They read signals and plain parameters
only, never simulator code, so they run the same on a simulated run and on a real car's log.
"""
