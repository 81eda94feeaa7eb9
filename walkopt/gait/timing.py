"""Gait timing on the sample grid, and which support each sample belongs to.

Footsteps are numbered F_0, F_1 (the two feet at the start: right, then left), F_2, F_3, … (the
steps, alternating right and left). The walk is, in samples of T:

    initial double support on (F_0, F_1)  → single support 1 on F_1 → double support →
    single support 2 on F_2 → … → single support Q on F_Q → final double support on (F_Q, F_{Q+1})

During single support q the other foot swings from F_{q-1} to F_{q+1}; it lifts off at the first
sample of single support q and touches down at its last. With T equal to the double-support duration
(paper, section IV) every sample belongs to one single support, including the two transition
instants, except the samples of the initial and final double supports. So a single support owns
``single_support/T + 1`` samples and a cycle is ``(single_support + double_support)/T`` samples.
``Q = steps + 1``: F_{Q+1} is the stop step, beside F_Q.

With ``gait.step_timing = adaptive`` a run's timing can change: single support q may last
``n_single + delays[q - 1]`` samples (:meth:`GaitTiming.with_touchdown`), and every later phase
shifts by the same amount. Without delays (the default) the arithmetic is the fixed one above.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

from walkopt.config import GaitParams

NEVER = -(10**9)  # touchdown sample of the two feet that start on the ground


@dataclass(frozen=True)
class Support:
    """The support at one sample: one footstep (single) or two (double)."""

    footsteps: tuple[int, ...]

    @property
    def is_double(self) -> bool:
        return len(self.footsteps) == 2


@dataclass(frozen=True)
class GaitTiming:
    """Integer sample arithmetic of the gait.

    Attributes:
        T: sampling period [s].
        n_initial: samples of the initial double support.
        n_single: single support duration in samples (the support owns n_single + 1 samples).
        n_cycle: samples per step (single + double support).
        n_final: samples simulated after the stop step.
        steps: walking steps before the stop step.
        delays: samples added to single support 1, 2, … (negative: shortened); empty for the
            nominal timing.
    """

    T: float
    n_initial: int
    n_single: int
    n_cycle: int
    n_final: int
    steps: int
    delays: tuple[int, ...] = ()

    @staticmethod
    def from_params(gait: GaitParams) -> GaitTiming:
        """Timing of ``gait`` (durations already validated as multiples of T)."""
        return GaitTiming(
            T=gait.sampling_period,
            n_initial=gait.samples("initial_double_support"),
            n_single=gait.samples("single_support"),
            n_cycle=gait.samples("single_support") + gait.samples("double_support"),
            n_final=gait.samples("final_double_support"),
            steps=gait.steps,
        )

    @property
    def last_single_support(self) -> int:
        """Q: the last single support (on F_Q); F_{Q+1} is the stop step."""
        return self.steps + 1

    @property
    def n_footsteps(self) -> int:
        """Footsteps in the walk, F_0 … F_{Q+1}."""
        return self.steps + 3

    @property
    def end_sample(self) -> int:
        """Last sample simulated."""
        return self.touchdown(self.n_footsteps - 1) + self.n_final

    def single_support_start(self, q: int) -> int:
        """First sample of single support q >= 1."""
        return self.n_initial + (q - 1) * self.n_cycle + sum(self.delays[: max(0, q - 1)])

    def single_support_samples(self, q: int) -> int:
        """Duration of single support q in samples (n_single unless delayed)."""
        return self.n_single + (self.delays[q - 1] if 0 < q <= len(self.delays) else 0)

    def touchdown(self, j: int) -> int:
        """Sample at which footstep F_j lands (``NEVER`` for F_0 and F_1)."""
        if j < 2:
            return NEVER
        return self.single_support_start(j - 1) + self.single_support_samples(j - 1)

    def with_touchdown(self, j: int, sample: int) -> GaitTiming:
        """This timing with footstep F_j (2 <= j < n_footsteps) landing at ``sample``: its single
        support j - 1 lengthened or shortened, every later phase shifted by as much."""
        q = j - 1
        delays = list(self.delays) + [0] * max(0, q - len(self.delays))
        delays[q - 1] += sample - self.touchdown(j)
        while delays and delays[-1] == 0:
            delays.pop()
        return replace(self, delays=tuple(delays))

    def liftoff(self, j: int) -> int:
        """Sample at which the foot that lands on F_j (j >= 2) lifts off."""
        return self.single_support_start(j - 1)

    def support(self, sample: int) -> Support:
        """The support owning ``sample`` (samples before 0 belong to the initial double support)."""
        if sample < self.n_initial:
            return Support((0, 1))
        Q = self.last_single_support
        if self.delays:
            q = 1
            while q < Q and sample >= self.single_support_start(q + 1):
                q += 1
            offset, n_single = sample - self.single_support_start(q), self.single_support_samples(q)
        else:
            q, offset = divmod(sample - self.n_initial, self.n_cycle)
            q, n_single = q + 1, self.n_single
        if q > Q or (q == Q and offset > n_single):
            return Support((Q, Q + 1))
        return Support((q,)) if offset <= n_single else Support((q, q + 1))

    def interval_support(self, sample: int) -> Support:
        """The support during the open interval (sample, sample + 1): a double support between
        two single supports is the convex hull of both feet."""
        a, b = self.support(sample), self.support(sample + 1)
        if a == b:
            return a
        if a.is_double:
            return a
        return Support((a.footsteps[0], b.footsteps[-1]))

    def known(self, sample: int) -> int:
        """Index c of the last footstep already on the ground at ``sample`` (touchdown <= sample)."""
        c = 1
        while c + 1 < self.n_footsteps and self.touchdown(c + 1) <= sample:
            c += 1
        return c

    def n_free_footsteps(self, horizon: int) -> int:
        """m: the most future footsteps that the samples k+1 … k+N refer to, over the whole walk."""
        m = 1
        for k in range(self.end_sample + 1):
            c = self.known(k)
            future = {
                j for i in range(1, horizon + 1) for j in self.support(k + i).footsteps if j > c
            }
            m = max(m, len(future))
        return m

    def touchdown_window(self, j: int, k: int, single_support_min: float,
                         single_support_max: float) -> range:  # fmt: skip
        """Touchdown samples F_j may be moved to at the tick of sample k: after k, with its single
        support lasting between ``single_support_min`` and ``single_support_max`` [s]."""
        liftoff = self.liftoff(j)
        return range(
            max(k + 1, liftoff + round(single_support_min / self.T)),
            liftoff + round(single_support_max / self.T) + 1,
        )

    def reaction_samples(self, min_reaction_time: float) -> int:
        """Samples after the detecting tick before which no touchdown is moved to."""
        return int(math.ceil(min_reaction_time / self.T - 1e-9))

    def horizon_fits(self, k: int, c: int, horizon: int, m: int) -> bool:
        """Whether samples k+1 … k+horizon refer to at most m footsteps after F_c."""
        future = {j for i in range(1, horizon + 1) for j in self.support(k + i).footsteps if j > c}
        return len(future) <= m

    def step_of_time(self, t: float) -> int:
        """Index of the last footstep that has landed at time t [s]."""
        return self.known(int(t / self.T + 1e-9))
