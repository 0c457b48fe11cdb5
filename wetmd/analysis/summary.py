"""What `wetmd analyze` finds in one run: `RunSummary`, its fits and its per-snapshot series.

`wetmd.analysis.run.analyze_run` fills a `RunSummary` from a run file. Figures, reports
and studies read its attributes; `RunSummary.to_json` writes the flat record of
``summary.json`` (its keys are listed in docs/api.md), and `RunSummary.describe` one of
its values for people, or why there is none.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..records import finite_or_none
from .clusters import FRACTAL_MIN_MASS, MIN_PER_BIN, Clusters, PooledFractal
from .cooling import LATE_BELOW, MIN_FIT_SAMPLES, CoolingFit
from .growth import SCALING_START, GrowthFit, GrowthFits
from .partition import cluster_energies
from .structure import TWO_REGIME_MIN_MASS, LargestCluster

ASYMPTOTIC_TEMPERATURE = 0.06
"""The coordination number's asymptotic value is taken when T first drops below this [dE] (Fig. 19)."""

KINDS = ("tr", "rot", "int")
"""The parts of the energy partition: translation, rotation and internal motion of the clusters."""


@dataclass
class SnapshotSeries:
    """One value per snapshot, in snapshot order (`add`). Temperatures [energy], None
    where a kind has no degrees of freedom; `dof_fraction_*` the kind's share of the 3N
    degrees of freedom; `*_without_percolating` the partition with percolating clusters
    left out; `coordination_mean` over the largest cluster; `size_distributions[k][m]`
    the clusters of mass m."""

    cluster_count: list = field(default_factory=list)
    cluster_mass_mean: list = field(default_factory=list)
    largest_cluster_fraction: list = field(default_factory=list)
    multi_particle_clusters: list = field(default_factory=list)
    T_tr: list = field(default_factory=list)
    T_rot: list = field(default_factory=list)
    T_int: list = field(default_factory=list)
    dof_fraction_tr: list = field(default_factory=list)
    dof_fraction_rot: list = field(default_factory=list)
    dof_fraction_int: list = field(default_factory=list)
    T_tr_without_percolating: list = field(default_factory=list)
    T_rot_without_percolating: list = field(default_factory=list)
    T_int_without_percolating: list = field(default_factory=list)
    coordination_mean: list = field(default_factory=list)
    percolating: list = field(default_factory=list)
    reaches_across: list = field(default_factory=list)
    bound_pairs_left_out: list = field(default_factory=list)
    size_distributions: list = field(default_factory=list)

    def add(self, clusters: Clusters) -> np.ndarray:
        """Append the snapshot `clusters` describe; returns the coordination of each
        particle of its largest cluster."""
        energies = cluster_energies(clusters)
        every = energies.partition()  # every cluster: the paper's (Fig. 5)
        former = energies.partition(~clusters.percolating)
        coordination = clusters.coordination()[clusters.labels == clusters.largest]
        self.cluster_count.append(int(clusters.count))
        self.multi_particle_clusters.append(int(np.count_nonzero(clusters.masses >= 2)))
        self.cluster_mass_mean.append(clusters.mean_mass)
        self.largest_cluster_fraction.append(clusters.largest_fraction)
        for kind in KINDS:
            self.temperature(kind).append(finite_or_none(getattr(every, f"T_{kind}")))
            self.dof_fraction(kind).append(getattr(every, f"f_{kind}") / (3 * clusters.state.n_particles))
            self.temperature(kind, percolating=False).append(finite_or_none(getattr(former, f"T_{kind}")))
        self.coordination_mean.append(float(coordination.mean()))
        self.percolating.append(bool(clusters.percolating.any()))
        self.reaches_across.append(bool(clusters.reaches_across.any()))
        self.bound_pairs_left_out.append(clusters.bound_left_out)
        self.size_distributions.append(clusters.size_distribution.tolist())
        return coordination

    def temperature(self, kind: str, percolating: bool = True) -> list:
        """T_tr, T_rot or T_int (`kind` "tr", "rot", "int") per snapshot, with or without the
        percolating clusters."""
        return getattr(self, f"T_{kind}" if percolating else f"T_{kind}_without_percolating")

    def dof_fraction(self, kind: str) -> list:
        """The share of the 3N degrees of freedom of `kind` per snapshot."""
        return getattr(self, f"dof_fraction_{kind}")


@dataclass(frozen=True)
class Coordination:
    """The coordination numbers in the largest cluster at `time` [time]: their `mean` and
    `histogram` (particles per number), taken when T first drops below
    ASYMPTOTIC_TEMPERATURE dE (`reached_threshold`), else at the last snapshot."""

    time: float
    mean: float
    histogram: list
    reached_threshold: bool

    @classmethod
    def of(cls, time: float, coordination: np.ndarray, reached_threshold: bool) -> "Coordination":
        return cls(float(time), float(coordination.mean()), np.bincount(coordination).tolist(), reached_threshold)


@dataclass
class RunSummary:
    """Every observable of the paper from one run file (`wetmd.analysis.run.analyze_run`).

    The run: its `file`, `engine` ("ed", "md"), `status` ("complete", "failed: ...", ...)
    and scene values (`n_particles`, `film`, `rupture_distance` [d], `volume_fraction`,
    `T0` and `rupture_energy` [energy], `t0_theory` [time], None for a dry gas). Samples:
    `time` [time] and `temperature` [energy]; snapshots: `snapshot_time` [time] and
    `series`. Fits: `cooling`, `growth`, `fractal` (D_f from r_g(m) over t0 <= t < t_p);
    `percolation_time` (a cluster wraps around the box) and `reach_across_time` (one joins
    opposite faces) [time], None where none does. At the last snapshot (None without
    snapshots): the `largest` cluster's structure at `largest_cluster_time`, the
    `coordination`, and `T_int_over_T_end`, T_int over the gas temperature.
    """

    file: str
    engine: str | None
    status: str
    n_particles: int
    film: str
    rupture_distance: float
    volume_fraction: float
    T0: float
    rupture_energy: float
    t0_theory: float | None
    time: np.ndarray
    temperature: np.ndarray
    snapshot_time: np.ndarray
    series: SnapshotSeries
    cooling: CoolingFit
    growth: GrowthFits
    fractal: PooledFractal
    percolation_time: float | None
    reach_across_time: float | None
    largest: LargestCluster | None
    largest_cluster_time: float | None
    coordination: Coordination | None
    T_int_over_T_end: float | None

    @property
    def name(self) -> str:
        """The run file's name."""
        return Path(self.file).name

    def in_t0(self, time) -> np.ndarray:
        """`time` [time] in units of t0 (as given for a dry gas)."""
        return np.asarray(time, dtype=float) / (self.t0_theory or 1.0)

    def status_note(self) -> str | None:
        """One line naming a run that did not complete (failed, interrupted, still running),
        and what the analysis left out; None for a complete run."""
        if self.status == "complete":
            return None
        last = float(self.time[-1])
        upto = f"t = {last:.4g} tau" + (f" ({last / self.t0_theory:.3g} t0)" if self.t0_theory else "")
        if self.status.startswith("failed"):
            return f"this run FAILED ({self.status}); the analysis uses its samples before the failure, up to {upto}"
        return f"this run did not complete (status: {self.status}); the analysis covers it up to {upto}"

    def to_json(self) -> dict:
        """The flat record of ``summary.json``: numbers, lists and None (not fitted)."""
        cooling, growth, fractal = self.cooling, self.growth, self.fractal
        out = {
            "file": self.file, "engine": self.engine, "n_particles": self.n_particles, "film": self.film,
            "rupture_distance": self.rupture_distance, "volume_fraction": self.volume_fraction, "T0": self.T0,
            "rupture_energy": self.rupture_energy, "gamma_late_ci": list(cooling.gamma_interval),
            "late_start_time": cooling.late_start_time, "late_samples": cooling.late_samples,
            "reach_across_time": self.reach_across_time,
            "fractal_time_window": list(fractal.time_window) if fractal.time_window else None,
            "fractal_snapshots": fractal.snapshots, "fractal_dimension_rg_trend": fractal.trend,
            "fractal_dimension_rg_ci": [finite_or_none(v) for v in fractal.interval],
            "fractal_fit_window": [finite_or_none(v) for v in fractal.fit.window], "fractal_fit_bins": fractal.fit.bins,
            "rg_log_prefactor": finite_or_none(fractal.fit.log_prefactor),
            "time": self.time.tolist(), "temperature": self.temperature.tolist(),
            "snapshot_time": self.snapshot_time.tolist(), **vars(self.series),
            "rg_mass": {"mass": fractal.masses.tolist(), "radius": fractal.radii.tolist()},
            "growth_octaves_t0": growth.octaves, "growth_t_star": finite_or_none(growth.free.t_star),
            "status": self.status,
        }
        if cooling.early_samples is not None:
            out["t0_fit_samples"] = cooling.early_samples
        for suffix, fit in self._growth_fits():
            out.update(_growth_record(fit, suffix))
        if self.largest is not None:
            out.update(self._largest_record())
        out.update(self.headline())
        return out

    def headline(self) -> dict:
        """The SUMMARY_KEYS values of `to_json` (those at the last snapshot only where there
        is one), without building the rest of the record."""
        out = {"t0_theory": self.t0_theory, "t0_fit": self.cooling.t0, "gamma_late": self.cooling.gamma,
               "percolation_time": self.percolation_time,
               "fractal_dimension_rg": finite_or_none(self.fractal.fit.d_f),
               **{f"growth_exponent{suffix}": finite_or_none(fit.xi) for suffix, fit in self._growth_fits()}}
        if self.largest is not None:
            box = self.largest.box_dimensions
            out.update({"fractal_dimension_box": finite_or_none(box[0]) if box else None,
                        "coordination_final": self.coordination.mean, "T_int_over_T_end": self.T_int_over_T_end})
        return out

    def _growth_fits(self) -> tuple:
        """(key suffix, `GrowthFit`) of the growth fits in summary.json."""
        growth = self.growth
        return ("_t0", growth.onset), ("_scaling", growth.scaling), ("", growth.free)

    def _largest_record(self) -> dict:
        largest, coordination = self.largest, self.coordination
        box, fit = largest.box_dimensions, largest.box_fit
        out = {
            "largest_cluster_time": self.largest_cluster_time, "largest_cluster_mass": largest.mass,
            "box_counting": {"size": largest.box_sizes.tolist(), "count": largest.box_counts.tolist()},
            "box_counting_window": [finite_or_none(v) for v in largest.box_window],
            "fractal_dimension_box_large": finite_or_none(box[1]) if box else None,
            "box_crossover_length": finite_or_none(fit.crossover) if fit else None,
            "box_crossover_count": finite_or_none(fit.at_crossover) if fit else None,
            "coordination_final_time": coordination.time,
            "coordination_final_reached_threshold": coordination.reached_threshold,
            "coordination_histogram": coordination.histogram,
        }
        if largest.partial_mass is not None:
            partial, fit = largest.partial_dimensions, largest.partial_fit
            out.update({
                "partial_clusters": {"mass": largest.partial_mass.tolist(), "radius": largest.partial_radius.tolist()},
                "fractal_dimension_partial_small": finite_or_none(partial[0]) if partial else None,
                "fractal_dimension_partial_large": finite_or_none(partial[1]) if partial else None,
                "partial_crossover_mass": finite_or_none(fit.crossover) if fit else None,
                "partial_crossover_radius": finite_or_none(fit.at_crossover) if fit else None,
            })
        return out

    def describe(self, key: str) -> str:
        """The ``summary.json`` value `key` (one of SUMMARY_KEYS) for people: the number with
        its interval and window, or why there is none (e.g. no late regime)."""
        value = self.headline().get(key)
        t0 = self.t0_theory
        ends = f"t = {self.time[-1] / t0:.3g} t0" if t0 else f"t = {self.time[-1]:.4g}"
        if value is None:
            return self._why_none(key, ends)
        fractal, growth = self.fractal, self.growth
        if key == "fractal_dimension_rg":
            if fractal.snapshots == 0:
                where = "the last snapshot alone, before t0: no snapshot in the aggregation regime"
            else:
                where = f"{fractal.snapshots} snapshot{'s' if fractal.snapshots > 1 else ''} in t0 <= t < t_p"
            return f"{value:.3g}{_interval(fractal.interval)} (from {where})"
        if key == "coordination_final" and not self.coordination.reached_threshold:
            return f"{value:.3g} (last snapshot: T stays above {ASYMPTOTIC_TEMPERATURE} dE)"
        if key == "gamma_late":
            return f"{value:.4g}{_interval(self.cooling.gamma_interval)}"
        if key == "growth_exponent_scaling":
            start, end = self.in_t0(growth.scaling.window)
            return (f"{value:.3g}{_interval(growth.scaling.xi_interval)} (t* = t0, snapshots {start:.3g}-{end:.3g} "
                    "t0: the scaling regime)")
        if key == "growth_exponent_t0":
            local = ""
            if t0 and growth.octaves:
                local = "; by octave of t - t0: " + ", ".join(
                    f"{xi:.2g} ({(a - t0) / t0:.2g}-{(b - t0) / t0:.2g} t0)" for a, b, xi in growth.octaves)
            return f"{value:.3g}{_interval(growth.onset.xi_interval)} (t* = t0{local})"
        if key == "growth_exponent":
            onset = f"t* = {growth.free.t_star / t0:.3g} t0 fitted" if t0 else "t* fitted"
            return f"{value:.3g}{_interval(growth.free.xi_interval)} ({onset})"
        return f"{value:.4g}" if isinstance(value, float) else str(value)

    def _why_none(self, key: str, ends: str) -> str:
        """Why the ``summary.json`` value `key` is None."""
        cooling, largest = self.cooling, self.largest
        growth_reason = (f"not fitted: {self.growth.onset.points} snapshots after t0 before the largest "
                         f"cluster holds half the particles, fewer than 5 (up to {ends})")
        early = cooling.early_samples or 0
        mass = largest.mass if largest is not None else 0
        reasons = {
            "growth_exponent_scaling": (f"not fitted: {self.growth.scaling.points} snapshots from "
                                        f"{SCALING_START:g} t0 to the percolation time, fewer than 5 (up to {ends})"),
            "growth_exponent_t0": growth_reason,
            "growth_exponent": growth_reason,
            "t0_theory": "none (dry gas: no early law)",
            "t0_fit": (f"not fitted ({early} points in 0 < t <= t0/2, fewer than {MIN_FIT_SAMPLES})"
                       if early < MIN_FIT_SAMPLES else "not fitted (the temperature does not fall)"),
            "gamma_late": (f"not fitted: no late regime (T stays above {LATE_BELOW} dE up to {ends})"
                           if not cooling.late_samples else
                           f"not fitted ({cooling.late_samples} samples below {LATE_BELOW} dE, fewer than 3)"),
            "percolation_time": f"no percolating cluster up to {ends}",
            "fractal_dimension_rg": (f"not fitted (fewer than 2 bins of {MIN_PER_BIN}+ clusters of mass >= "
                                     f"{FRACTAL_MIN_MASS})"),
            "fractal_dimension_box": (f"not fitted (largest cluster of {mass} particles; the two-regime fit needs "
                                      f"{TWO_REGIME_MIN_MASS}+)" if mass < TWO_REGIME_MIN_MASS else
                                      "not fitted (too few box sizes between the saturations)"),
            "coordination_final": "none (no snapshot)",
            "T_int_over_T_end": ("none: no internal degrees of freedom at the last snapshot (every particle single) "
                                 "or T = 0"),
        }
        return reasons.get(key, "none")


SUMMARY_KEYS = ("t0_theory", "t0_fit", "gamma_late", "percolation_time", "fractal_dimension_rg",
                "growth_exponent_scaling", "growth_exponent_t0", "growth_exponent", "fractal_dimension_box",
                "coordination_final", "T_int_over_T_end")
"""The values `wetmd analyze` prints per run and writes in summary.md's table."""


def _growth_record(fit: GrowthFit, suffix: str) -> dict:
    """A growth fit's interval, window and snapshots in summary.json (its xi: `RunSummary.headline`)."""
    out = {f"growth_exponent{suffix}_ci": [finite_or_none(v) for v in fit.xi_interval],
           f"growth_window{suffix}": [finite_or_none(v) for v in fit.window]}
    if suffix:
        out[f"growth_snapshots{suffix}"] = fit.points
    return out


def _interval(bounds) -> str:
    """" [low, high]" to three digits, or "" where either bound is missing."""
    low, high = (finite_or_none(v) for v in bounds)
    return f" [{low:.3g}, {high:.3g}]" if low is not None and high is not None else ""

