"""Processes: the units the engine composes, in the manner of xarray-simlab.

A process declares what it touches, and tests/engine/test_declarations.py holds it to
that on real scenes (anything touched and not declared, or declared and never touched,
fails the test):

- `state`       the population arrays it allocates and owns (read and written freely);
- `reads`       population arrays of others (the engine's volume, shape, hardness and
                composition, other processes' state) and step values it reads: the
                per-impact values of `StepContext.values` and the context's data
                (model.engine.context.STEP_INPUTS);
- `writes`      the same kinds of names it writes (not its own state);
- `properties`  material properties of `Engine.props` it reads (also through `ctx.mix`);
- `derives`     material properties it computes from others and adds to `Engine.props`.

A step value must be written before it is read: PROCESS_ORDER (model/effects.py) runs
every writer before its readers, which the same test checks.  It also declares the output
variables it adds and the validity counters it raises.  An effect (what a scene names)
switches on one or more processes; a process that no enabled effect names is never
constructed, so it allocates nothing, runs nothing and adds no output.

Hooks, all optional, called by the engine in process order:
- `allocate(engine)`        create the arrays in `state` (at construction)
- `impact(ctx)`             work on the particles caught in this time step
- `merge(ctx, a, b, into, encapsulated)`
                            state of welded particles: a, b parent snapshots, the
                            composite at slot `into`; `encapsulated` marks A-B-A pairs
- `split(ctx, slots, parent, share)` state of the fragments of fractured particles
                            (`share`: each fragment's share of the parent's volume,
                            None for the paper's two equal halves)
- `record(engine, out, k)`  write output variables at output time index k
"""

from dataclasses import dataclass
from typing import ClassVar


@dataclass(frozen=True)
class Var:
    """An output variable: dimensions, CF units and long name."""

    dims: tuple[str, ...]
    units: str
    long_name: str
    dtype: str = "float64"


@dataclass(frozen=True)
class Counter:
    """A validity counter: simulation particle-impacts at which something happened.

    kind "domain": the scene left the domain where the paper's analysis holds.
    kind "information": a documented, handled boundary of the model (not an exit).
    """

    long_name: str
    kind: str  # "domain" or "information"


class Process:
    state: ClassVar[tuple[str, ...]] = ()
    reads: ClassVar[tuple[str, ...]] = ()
    writes: ClassVar[tuple[str, ...]] = ()
    properties: ClassVar[tuple[str, ...]] = ()
    derives: ClassVar[tuple[str, ...]] = ()
    outputs: ClassVar[dict[str, Var]] = {}
    counters: ClassVar[dict[str, Counter]] = {}

    def __init__(self, engine):
        self.engine = engine
        self.allocate(engine)

    def allocate(self, engine) -> None:
        pass

    def impact(self, ctx) -> None:
        pass

    def merge(self, ctx, a: dict, b: dict, into, encapsulated) -> None:
        pass

    def split(self, ctx, slots, parent: dict, share) -> None:
        pass

    def record(self, engine, out: dict, k: int) -> None:
        pass

    def scalars(self, engine, times, out: dict) -> dict[str, tuple[Var, float]]:
        """Per-scene values that summarise the recorded trajectories (no time dimension)."""
        return {}

    def output_vars(self, engine) -> dict[str, Var]:
        """Output variables for this scene (most processes: the class-level `outputs`)."""
        return dict(self.outputs)

    def counter_vars(self, engine) -> dict[str, Counter]:
        """Validity counters for this scene (most processes: the class-level `counters`)."""
        return dict(self.counters)
