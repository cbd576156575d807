"""A periodic loop on absolute wall-clock deadlines, for the plant's real-time mode.

Tick i is due at t_0 + i T (CLOCK_MONOTONIC, T the period in seconds): the loop sleeps until the
deadline, calls the tick, and measures the lateness of each wake-up, so a slow tick or a late
wake-up does not shift the later deadlines (a relative timer drifts by every delay it sees). A
tick that ends after the next deadline is an overrun: the deadlines it covered are skipped, not
run back to back, because a burst of late plant steps is worse than a dropped one in real time
(the simulated time then lags the wall clock by the skipped periods: count them in ``overruns``).

The tick period jitter reported is |period − T| between successive ticks [s] (the same measure
as a 100 Hz loop's p99 jitter figure), over a rolling window of the last ``window`` periods.
No ROS, no threads of its own: the plant node runs :meth:`Pacer.run` in a thread.
"""

from __future__ import annotations

import threading
import time
from collections import deque
from collections.abc import Callable

import numpy as np


class Pacer:
    """Calls ``tick()`` every ``period_s`` seconds of wall time until it returns False or stop."""

    def __init__(
        self,
        period_s: float,
        tick: Callable[[], bool],
        *,
        window: int = 6000,
        clock: Callable[[], float] = time.monotonic,
        sleep: Callable[[float], None] = time.sleep,
    ):
        if not period_s > 0.0:
            raise ValueError(f"period_s must be positive, got {period_s}")
        self.period_s = period_s
        self._tick = tick
        self._clock = clock
        self._sleep = sleep
        self._periods: deque[float] = deque(maxlen=window)
        self._lock = threading.Lock()  # the window is read from another thread (diagnostics)
        self.overruns = 0  # deadlines skipped because a tick ended after them
        self._last_start: float | None = None

    def run(self, stop: threading.Event) -> None:
        """Tick on the deadlines t_0 + i T until ``tick()`` returns False or ``stop`` is set."""
        deadline = self._clock()
        while not stop.is_set():
            delay = deadline - self._clock()
            if delay > 0.0:
                self._sleep(delay)
            if stop.is_set():
                return
            start = self._clock()
            if self._last_start is not None:
                with self._lock:
                    self._periods.append(start - self._last_start)
            self._last_start = start
            if not self._tick():
                return
            deadline += self.period_s
            late = self._clock() - deadline
            if late > 0.0:
                skipped = int(late // self.period_s) + 1
                self.overruns += skipped
                deadline += skipped * self.period_s

    def jitter_s(self, percentile: float = 99.0) -> float | None:
        """The given percentile of |period − T| over the window [s]; None before two ticks."""
        with self._lock:
            periods = np.array(self._periods)
        if periods.size == 0:
            return None
        return float(np.percentile(np.abs(periods - self.period_s), percentile))
