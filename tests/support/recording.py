"""An engine that records what each process reads and writes, to hold processes to their
declarations (model/processes/base.py).

`RecordingEngine(scene)` is the numpy engine with three proxies in place:

- the population: arrays read (indexed, or used in any numpy operation) and written (assigned
  into), the snapshots of welded and fractured particles the merge and split hooks read, and
  the arrays a process allocates;
- the step context: its `values` dict (read, written) and its data attributes (`t`,
  `coating_hardness`, `composition`, `fractured`, ...); the structural ones (`engine`,
  `slots`, `pairs`, `key`, `values`, `mix`, `first`, `second`) are plumbing and not recorded;
- the engine's `props`, the material properties by species: read (also through `ctx.mix`)
  and added.

Each access is charged to the process whose hook is running.  The engine's own work (the
step, the weld and fracture events, the outputs every scene has) is charged to nobody, but
calling `engine.fracture` counts as writing the step value `fractured`, which it sets.
"""

from collections import Counter, defaultdict

from numpy.lib.mixins import NDArrayOperatorsMixin

import model.engine.engine
from model.engine import Engine
from model.engine.context import StepContext
from model.processes.base import Process

HOOKS = ("allocate", "impact", "merge", "split", "record", "output_vars", "counter_vars")
ENGINE = "engine"
#: Attributes of the step context that are plumbing, not data.
STRUCTURE = {"engine", "slots", "pairs", "key", "values", "mix", "first", "second"}


class Recorder:
    def __init__(self):
        self.stack: list[str] = []
        # (process name, kind) -> names; kinds: read, write, allocate, property, derive
        self.log: dict[tuple[str, str], set[str]] = defaultdict(set)
        self.calls: Counter[tuple[str, str]] = Counter()  # (process name, hook) -> calls

    def touch(self, kind: str, name: str) -> None:
        if self.stack and self.stack[-1] != ENGINE:
            self.log[self.stack[-1], kind].add(name)

    def of(self, process: str, kind: str) -> set[str]:
        return self.log.get((process, kind), set())

    def running(self, name: str):
        recorder = self

        class Frame:
            def __enter__(self):
                recorder.stack.append(name)

            def __exit__(self, *exc):
                recorder.stack.pop()

        return Frame()


def _plain(value):
    if isinstance(value, RecordingArray):
        value.recorder.touch("read", value.name)
        return value.array
    if isinstance(value, list | tuple):
        return type(value)(_plain(v) for v in value)
    return value


class RecordingArray(NDArrayOperatorsMixin):
    """A population array: indexing or any numpy use is a read, assigning into it a write.
    Whatever comes out is a plain array, so nothing derived from it records again."""

    def __init__(self, array, name, recorder):
        self.array, self.name, self.recorder = array, name, recorder

    def __getitem__(self, index):
        self.recorder.touch("read", self.name)
        return self.array[_plain(index)]

    def __setitem__(self, index, value):
        self.recorder.touch("write", self.name)
        self.array[_plain(index)] = _plain(value)

    def __array__(self, dtype=None, copy=None):
        self.recorder.touch("read", self.name)
        return self.array if dtype is None else self.array.astype(dtype)

    def __array_ufunc__(self, ufunc, method, *inputs, **kwargs):
        if "out" in kwargs:
            for target in kwargs["out"]:
                if isinstance(target, RecordingArray):
                    target.recorder.touch("write", target.name)
            kwargs["out"] = tuple(
                t.array if isinstance(t, RecordingArray) else t for t in kwargs["out"]
            )
        return getattr(ufunc, method)(*(_plain(v) for v in inputs), **kwargs)

    def __array_function__(self, func, types, args, kwargs):
        return func(*_plain(args), **{k: _plain(v) for k, v in kwargs.items()})

    def __len__(self):
        return len(self.array)

    def __getattr__(self, name):  # shape, ndim, dtype: no data; anything else reads it
        if name not in ("shape", "ndim", "dtype", "size"):
            self.recorder.touch("read", self.name)
        return getattr(self.array, name)


class RecordingSnapshot(dict):
    """The copies `Population.take` makes of welded and fractured particles."""

    def __init__(self, values, recorder):
        super().__init__(values)
        self.recorder = recorder

    def __getitem__(self, name):
        self.recorder.touch("read", name)
        return super().__getitem__(name)


class RecordingPopulation:
    def __init__(self, population, recorder):
        self._population, self._recorder = population, recorder

    def __getitem__(self, name):
        return RecordingArray(self._population[name], name, self._recorder)

    def __contains__(self, name):  # asking whether an array exists reads no data
        return name in self._population

    @property
    def volume(self):
        return self["volume"]

    def allocate(self, name, values, owner):
        self._recorder.touch("allocate", name)
        return self._population.allocate(name, values, owner)

    def take(self, slots):
        return RecordingSnapshot(self._population.take(slots), self._recorder)

    def held_volume(self):
        self._recorder.touch("read", "volume")
        return self._population.held_volume()

    def __getattr__(self, name):  # n, weight, species, remove, duplicate, rescale, ...
        return getattr(self._population, name)


class RecordingValues(dict):
    """StepContext.values: the per-impact values the processes of one step pass on."""

    def __init__(self, values, recorder):
        super().__init__(values)
        self.recorder = recorder
        self.original = values

    def __getitem__(self, name):
        self.recorder.touch("read", name)
        return super().__getitem__(name)

    def get(self, name, default=None):
        self.recorder.touch("read", name)
        return super().get(name, default)

    def __setitem__(self, name, value):
        self.recorder.touch("write", name)
        super().__setitem__(name, value)
        self.original[name] = value


class RecordingContext:
    def __init__(self, ctx, recorder):
        object.__setattr__(self, "_ctx", ctx)
        object.__setattr__(self, "_recorder", recorder)
        object.__setattr__(self, "values", RecordingValues(ctx.values, recorder))

    def __getattr__(self, name):
        if name not in STRUCTURE:
            self._recorder.touch("read", name)
        return getattr(self._ctx, name)

    def __setattr__(self, name, value):
        self._recorder.touch("write", name)
        setattr(self._ctx, name, value)


class RecordingProps(dict):
    """Engine.props: material properties, a vector over the species for each name."""

    def __init__(self, props, recorder):
        super().__init__(props)
        self.recorder = recorder

    def __getitem__(self, name):
        self.recorder.touch("property", name)
        return super().__getitem__(name)

    def __setitem__(self, name, value):
        self.recorder.touch("derive", name)
        super().__setitem__(name, value)


class RecordingEngine(Engine):
    """The numpy engine with the proxies in place; `recorder` holds what each process did."""

    def __init__(self, scene, recorder: Recorder):
        self.recorder = recorder
        super().__init__(scene.with_numerics(kernel="numpy"))

    def _initial_population(self):
        population = super()._initial_population()
        self.props = RecordingProps(self.props, self.recorder)
        return RecordingPopulation(population, self.recorder)

    def fracture(self, ctx, positions, shares=None):
        self.recorder.touch("write", "fractured")
        with self.recorder.running(ENGINE):
            super().fracture(ctx, positions, shares)

    def weld(self, ctx, first, second, encapsulated):
        with self.recorder.running(ENGINE):
            super().weld(ctx, first, second, encapsulated)


def record_hooks(monkeypatch, recorder: Recorder, classes) -> None:
    """Charge every hook of `classes` (Process subclasses) to its class, and hand the
    processes recording step contexts."""

    def charged(cls, hook):
        original = getattr(cls, hook)

        def run(self, *args, **kwargs):
            recorder.calls[cls.__name__, hook] += 1
            with recorder.running(cls.__name__):
                return original(self, *args, **kwargs)

        return run

    for cls in classes:
        assert issubclass(cls, Process)
        for hook in HOOKS:
            monkeypatch.setattr(cls, hook, charged(cls, hook))

    def context(*args, **kwargs):
        return RecordingContext(StepContext(*args, **kwargs), recorder)

    monkeypatch.setattr(model.engine.engine, "StepContext", context)
