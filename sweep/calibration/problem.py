"""The calibration as the estimator sees it: trial values -> the campaign's scenes -> runs.

A trial point u (unit coordinates, one per fitted field) sets every fitted field in the
base scene of each condition (the campaign's [scene] with that data file's --scene values),
at replicates 0 .. seeds-1 of the campaign's seed; the runs' trajectories are interpolated
(linearly) to each data file's times.
"""

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from model.config.scene import Scene
from sweep.calibration import misfit
from sweep.calibration.data import Series
from sweep.calibration.estimate import Evaluation, Problem
from sweep.evaluations import Evaluations, Run
from sweep.fields import Range


@dataclass(frozen=True)
class Condition:
    """One data file and the scene it was measured in."""

    data: Path
    settings: dict  # --scene: path -> raw value
    label: str  # the --scene text, or "" for the base scene itself
    scene: Scene  # the base scene at these settings
    series: tuple[Series, ...]


class Calibration(Problem):
    def __init__(
        self,
        evaluations: Evaluations,
        ranges: list[Range],
        conditions: list[Condition],
        seeds: int,
    ):
        self.evaluations, self.ranges, self.conditions = evaluations, ranges, conditions
        self.seeds = seeds
        self.k = len(ranges)
        self.series = [s for c in conditions for s in c.series]
        self.base_u = np.array([_base_coordinate(r) for r in ranges])

    def values(self, u) -> dict[str, float]:
        """SI value of each fitted field at u."""
        return {r.path: r.value(x) for r, x in zip(self.ranges, u, strict=True)}

    def scenes(self, u) -> list[list[Scene]]:
        """Per condition, the scene at u for each seed."""
        raw = {r.path: r.raw(v) for r, v in zip(self.ranges, self.values(u).values(), strict=True)}
        scenes = []
        for condition in self.conditions:
            first = self.evaluations.scene({**condition.settings, **raw})
            scenes.append([first.with_random(replicate=r) for r in range(self.seeds)])
        return scenes

    def evaluate(self, points, stage: str) -> list[Evaluation]:
        planned = [self.scenes(u) for u in points]
        stored = self.evaluations.run([s for per in planned for seeds in per for s in seeds])
        results = []
        for u, per_condition in zip(points, planned, strict=True):
            runs = [[] for _ in range(self.seeds)]  # seed -> series -> values
            for condition, scenes in zip(self.conditions, per_condition, strict=True):
                for seed, scene in enumerate(scenes):
                    run = stored[scene.digest()]
                    runs[seed] += [_at(run, series) for series in condition.series]
            evaluation = Evaluation(np.array(u), runs, math.nan, stage)
            evaluation.deviance = self.deviance(evaluation.mean, evaluation.var)
            results.append(evaluation)
        return results

    def deviance(self, mean, var) -> float:
        return misfit.deviance(self.series, mean, var, self.seeds)

    def runs(self, u) -> list[list[Run]]:
        """Per condition, the run of every seed at u."""
        scenes = self.scenes(u)
        stored = self.evaluations.run([s for seeds in scenes for s in seeds])
        return [[stored[scene.digest()] for scene in seeds] for seeds in scenes]


def _at(run: Run, series: Series) -> np.ndarray:
    return np.interp(series.times, run.time, run.series[series.quantity])


def _base_coordinate(r: Range) -> float:
    if r.log and not r.base > 0:
        return math.nan
    return r.coordinate(r.base)
