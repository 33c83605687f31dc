"""An observer over a prepared log with gaps (:mod:`observers.logs.resample`): one run per
stretch between re-initialisations, joined.

Where the log has a gap longer than its settings allow, the observer starts again from its
prior at the first sample after the gap (marked 2 in the prepared log's gap marks); a gap it
may bridge is run through as samples without a measurement (:meth:`observers.base.Observer.run`
with ``measured``).
"""

from __future__ import annotations

import numpy as np

from observers.base import Observer, ObserverRun
from observers.estimators.rts import smooth as smoothed
from observers.logs.resample import PreparedLog, segments


def run_with_gaps(
    observer: Observer, prepared: PreparedLog, *, smooth: bool = False
) -> ObserverRun:
    """Run the observer on a prepared log: once over the whole log when it has no
    re-initialisation, else once per stretch (each from the prior), the runs joined.
    smooth: each stretch through the RTS smoother (:func:`observers.estimators.rts.smooth`)
    instead."""

    signals, measured = prepared.signals(), prepared.measured

    def run(part: slice) -> ObserverRun:
        if smooth:
            return smoothed(observer, signals[part], measured[part])
        return observer.run(signals[part], measured=measured[part])

    parts = [run(part) for part in segments(prepared.gap_marks)]
    if len(parts) == 1:
        return parts[0]
    total = sum(part.time.size for part in parts)
    return ObserverRun(
        observer=parts[0].observer,
        state_names=parts[0].state_names,
        time=np.concatenate([p.time for p in parts]),
        states=np.concatenate([p.states for p in parts]),
        covariances=np.concatenate([p.covariances for p in parts]),
        innovations=np.concatenate([p.innovations for p in parts]),
        innovation_covariances=np.concatenate([p.innovation_covariances for p in parts]),
        updated=np.concatenate([p.updated for p in parts]),
        seconds_per_step=sum(p.seconds_per_step * p.time.size for p in parts) / total,
    )
