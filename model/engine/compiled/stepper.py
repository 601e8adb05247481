"""The compiled time step: kernel.c loaded through ctypes and driven between output times.

Both kernels consume the same random streams in the same order and agree to rounding;
the tests compare them step by step and in distribution.
"""

import ctypes

import numpy as np

from model.engine.compiled import build
from model.engine.compiled.gate import COUNTERS, HARDNESS_LAWS, READINGS, code
from model.physics.collision import hertz_compliance
from model.physics.mills.speeds import caught_speed_atoms

ERRORS = {
    -1: "out of memory",
    -2: "population exceeded its capacity",
    -3: "the population is empty",
}


#: Scalars the kernel takes unchanged from the mill and from the (one) species.
MILL_PARAMS = (
    "ball_radius",
    "ball_density",
    "coating_thickness",
    "media_hardness",
    "collision_frequency",
    "powder_charge",
    "packing_fraction",
)
MATERIAL_PARAMS = (
    "ductile",
    "hardness",
    "strength_coefficient",
    "hardening_exponent",
    "saturation_hardness",
    "voce_strain",
    "tensile_strength",
)


class _Params(ctypes.Structure):
    """kernel.c's Params, field for field."""

    _fields_ = (
        [
            (name, ctypes.c_int64)
            for name in (
                "hardening",
                "welding",
                "fracture",
                "lamellae",
                "pairing",
                "pcg64",
                "law",
                "exposure",
                "clock_since_formation",
                "strength_flow",
                "weld_zone",
                "target",
                "speed_atom_count",
            )
        ]
        + [("speed_atoms", ctypes.c_void_p)]
        + [
            (name, ctypes.c_double)
            for name in (
                "catch_probability",
                "velocity",
                *MILL_PARAMS,
                "mean_density",
                "max_strain",
                "rate_limit",
                "matching",
                "delta",
                *MATERIAL_PARAMS,
                "critical_strain",
                "log_crack_prefactor",
                "crack_exponent",
            )
        ]
    )


#: Population arrays in the kernel's order; None where an effect is off.
POP_ARRAYS = (
    ("volume", "volume"),
    ("shape", "shape"),
    ("hardness", "hardness"),
    ("species_strain", "species_strain"),
    ("surface_area", "surface_area"),
    ("exposed", "exposed_fraction"),
    ("formation_strain", "formation_strain"),
    ("layers", "layers"),
)


class _Pop(ctypes.Structure):
    _fields_ = [(field, ctypes.c_void_p) for field, _ in POP_ARRAYS] + [
        ("n", ctypes.c_int64),
        ("capacity", ctypes.c_int64),
        ("weight", ctypes.c_double),
        ("merged_away", ctypes.c_double),
    ]


class _Tally(ctypes.Structure):
    _fields_ = [
        ("impacts", ctypes.c_double),
        ("welds", ctypes.c_double),
        ("fractures", ctypes.c_double),
        ("impacts_per_particle", ctypes.c_double),
        ("steps", ctypes.c_int64),
        ("particle_impacts", ctypes.c_int64),
        ("counters", ctypes.c_int64 * len(COUNTERS)),
    ]


# --- loading -------------------------------------------------------------------------------

_library = None
_failure: str | None = None


def library():
    """The loaded kernel library, building it if needed; None (see `failure`) if impossible."""
    global _library, _failure
    if _library is None and _failure is None:
        try:
            lib = _load()
        except build.BuildError as error:
            _failure = str(error)
            return None
        lib.masweep_advance.restype = ctypes.c_int
        lib.masweep_advance.argtypes = [
            ctypes.POINTER(_Params),
            ctypes.POINTER(_Pop),
            ctypes.c_void_p,
            ctypes.c_void_p,
            ctypes.c_void_p,
            ctypes.POINTER(ctypes.c_double),
            ctypes.c_double,
            ctypes.POINTER(_Tally),
            ctypes.c_void_p,
        ]
        lib.masweep_scratch_bytes.restype = ctypes.c_int64
        lib.masweep_scratch_bytes.argtypes = [ctypes.c_int64]
        sizes = (ctypes.c_int64 * 3)()
        lib.masweep_struct_sizes(sizes)
        expected = [ctypes.sizeof(s) for s in (_Params, _Pop, _Tally)]
        if list(sizes) != expected:  # kernel.c and this module disagree: never run it
            _failure = (
                f"kernel.c's structs ({list(sizes)} bytes) differ from stepper.py's ({expected})"
            )
            return None
        _library = lib
    return _library


def _load() -> ctypes.CDLL:
    """The verified library, loaded; one that will not load is rebuilt once (BuildError)."""
    command = build.compiler()
    if command is None:
        raise build.BuildError("no C compiler found (install cc, or set CC)")
    path = build.built_library(command)
    try:
        return ctypes.CDLL(str(path))  # CDLL releases the GIL during calls
    except OSError:
        path = build.built_library(command, rebuild=True)
    try:
        return ctypes.CDLL(str(path))
    except OSError as error:
        raise build.BuildError(
            f"the kernel library {path} does not load, even rebuilt: {error}"
        ) from None


def failure() -> str | None:
    """Why the kernel library is unavailable (None if it loaded or was not tried)."""
    return _failure


# --- driving the kernel ---------------------------------------------------------------------


def _bitgen(generator: np.random.Generator) -> int:
    return generator.bit_generator.ctypes.bit_generator.value


class CompiledStepper:
    """Advances an Engine's population between output times with kernel.c."""

    def __init__(self, engine):
        self.engine = engine
        self.lib = library()
        self.params = _params(engine)
        # Deformation's speeds (docs/model.md 5.5), kept alive for the kernel to read.
        atoms = caught_speed_atoms(engine.scene.mill)
        self.speed_atoms = None if atoms is None else np.ascontiguousarray(atoms, dtype=np.float64)
        if self.speed_atoms is not None:
            self.params.speed_atoms = self.speed_atoms.ctypes.data
            self.params.speed_atom_count = len(self.speed_atoms)
        pop = engine.pop
        # n <= 2 target after each step and fractures at most double it within one.
        pop._reserve(4 * engine.target + 4)
        pop.pack()
        self.capacity = pop._capacity
        self.pop = _Pop()
        self._bind_arrays()
        # The kernel's scratch, allocated once and zeroed (kernel.c, masweep_scratch_bytes).
        self.scratch = np.zeros(self.lib.masweep_scratch_bytes(self.capacity), dtype=np.uint8)

    def _bind_arrays(self):
        pop = self.engine.pop
        for field, name in POP_ARRAYS:
            if name in pop:
                array = pop._arrays[name]
                assert array.dtype == np.float64 and array.flags.c_contiguous
                setattr(self.pop, field, array.ctypes.data)
            else:
                setattr(self.pop, field, None)
        if pop._capacity != self.capacity:  # the scratch is sized for it
            raise RuntimeError("the population's capacity changed under the compiled kernel")
        self.pop.capacity = self.capacity

    def advance(self, t: float, t_end: float) -> None:
        """Steps from t to the output time t_end, as Engine.run does with Engine._step."""
        engine, pop = self.engine, self.engine.pop
        self._bind_arrays()  # cheap, and safe should anything have reallocated them
        self.pop.n, self.pop.weight, self.pop.merged_away = pop.n, pop.weight, pop.merged_away
        tally, time = _Tally(), ctypes.c_double(t)
        streams = engine.streams
        status = self.lib.masweep_advance(
            ctypes.byref(self.params),
            ctypes.byref(self.pop),
            _bitgen(streams["impacts"]),
            _bitgen(streams["pairing"]),
            _bitgen(streams["speeds"]),
            ctypes.byref(time),
            t_end,
            ctypes.byref(tally),
            self.scratch.ctypes.data,
        )
        if status != 0:
            raise RuntimeError(
                f"compiled kernel: {ERRORS.get(status, status)} at t = {time.value} s"
            )
        pop.n, pop.weight, pop.merged_away = self.pop.n, self.pop.weight, self.pop.merged_away
        for key in ("impacts", "welds", "fractures"):
            engine.tally[key] += getattr(tally, key)
        engine.impacts_per_particle += tally.impacts_per_particle
        engine.steps += tally.steps
        engine.particle_impacts += tally.particle_impacts
        for name, value in zip(COUNTERS, tally.counters, strict=True):
            if name in engine.counters:
                engine.counters[name] += value


def _params(engine) -> _Params:
    """The kernel's parameters, computed as the processes compute them (same rounding)."""
    scene, physics = engine.scene, engine.scene.physics
    species = {name: values[0] for name, values in engine.props.items()}
    m = 1.0 / species["hardening_exponent"]
    prefactor = critical_strain = 0.0
    if scene.has("fracture"):  # the terms of log_critical_crack_length not varying per particle
        prefactor = (
            np.log(species["critical_j"])  # critical_j and critical_strain: ForgingFracture.derives
            + m * np.log(species["strength_coefficient"])
            - np.log(np.pi)
            - 0.5 * np.log(m)
        )
        critical_strain = species["critical_strain"]
    compliance = np.pi if physics.compliance == "printed" else 1.0  # as ColdWelding.allocate
    return _Params(
        hardening=scene.has("hardening"),
        welding=scene.has("welding"),
        fracture=scene.has("fracture"),
        lamellae=scene.has("lamellae"),
        pairing=engine.pairing,
        pcg64=type(engine.streams["impacts"].bit_generator) is np.random.PCG64,
        law=code(HARDNESS_LAWS, scene.powder[0].hardness_law),
        exposure=code(READINGS["exposure"], physics.exposure),
        clock_since_formation=physics.fracture_clock == "since_formation",
        strength_flow=physics.strength == "flow",
        weld_zone=physics.weld_region == "plastic_zone",
        target=engine.target,
        catch_probability=scene.numerics.catch_probability,
        velocity=scene.mill.impact_velocity,
        mean_density=engine.mean_density,
        max_strain=physics.max_impact_strain,
        rate_limit=physics.dynamic_strain_rate_limit,
        matching=physics.matching_constant,
        delta=compliance * hertz_compliance(species["elastic_modulus"], species["poisson_ratio"]),
        critical_strain=critical_strain,
        log_crack_prefactor=prefactor,
        crack_exponent=m,
        **{name: getattr(scene.mill, name) for name in MILL_PARAMS},
        **{name: species[name] for name in MATERIAL_PARAMS},
    )
