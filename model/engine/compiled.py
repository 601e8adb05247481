"""The compiled time step: kernel.c built on first use and driven through ctypes.

`numerics.kernel` chooses the implementation of the time step:

- "numpy": the processes of model/effects, composed per scene (the reference);
- "compiled": kernel.c, the same steps fused into one vectorised C pass, for the scenes
  `unsupported` accepts (one species; effects among deformation, hardening, welding,
  fracture and lamellae);
- "auto" (default): compiled where the scene is supported and a C compiler is
  available, numpy otherwise.  The dataset's `kernel` attribute says which ran.

Both consume the same random streams in the same order and agree to rounding; the
tests compare them step by step and in distribution.  The library is built with the
system C compiler (`CC`, else cc) into `__pycache__` beside this file (or a temporary
directory if that is read-only), keyed by the source, the flags and the CPU, so a
fresh checkout builds it once (about a second) and every process reuses it.
"""

import ctypes
import hashlib
import os
import platform
import shutil
import subprocess
import sys
import tempfile
import warnings
from pathlib import Path

import numpy as np

from model.appendix_a import hertz_compliance

SOURCE = Path(__file__).with_name("kernel.c")
#: -ffast-math only at compile time: linking with it would set flush-to-zero for the
#: whole process (crtfastmath), changing numpy's results elsewhere.
COMPILE_FLAGS = (
    "-O3",
    "-ffast-math",
    "-march=native",
    "-fvect-cost-model=unlimited",
    "-fPIC",
    "-std=c11",
) + (
    ("-mprefer-vector-width=512",) if platform.machine() in ("x86_64", "AMD64") else ()
)  # gcc prefers 256-bit vectors even where AVX-512 runs this kernel 1.2 times faster
LINK_FLAGS = ("-shared", "-lmvec", "-lm")

#: Effects the kernel implements; any other effect selects the numpy path.
COMPILED_EFFECTS = ("deformation", "hardening", "welding", "fracture", "lamellae")
LAWS = {"ludwik": 0, "voce": 1, "constant": 2}
EXPOSURE_MODES = {"impact": 0, "since_formation": 1, "cumulative": 2}
#: Validity counters in the kernel's order (Tally.counters).
COUNTERS = (
    "validity_approach_reaches_coating",
    "validity_particle_thicker_than_coating",
    "validity_media_hardness_reached",
    "validity_dynamic_fracture_regime",
    "validity_shape_factor_floor",
    "validity_below_comminution_limit",
)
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

    _fields_ = [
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
        )
    ] + [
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


# --- building and loading -----------------------------------------------------------------

_library = None
_failure: str | None = None


def _cpu_key() -> str:
    try:
        text = Path("/proc/cpuinfo").read_text()
        return next(line for line in text.splitlines() if line.startswith("flags"))
    except (OSError, StopIteration):
        return platform.processor() or platform.machine()


def _compiler() -> str | None:
    return os.environ.get("CC") or shutil.which("cc") or shutil.which("gcc")


def _key(compiler: str) -> str:
    digest = hashlib.sha256(SOURCE.read_bytes())
    for part in (*COMPILE_FLAGS, *LINK_FLAGS, compiler, _cpu_key(), sys.platform):
        digest.update(part.encode())
    return digest.hexdigest()[:16]


def _build_dirs():
    yield SOURCE.parent / "__pycache__"
    yield Path(tempfile.gettempdir()) / f"masweep-{os.getuid() if hasattr(os, 'getuid') else 0}"


def _build(compiler: str) -> Path:
    name = f"masweep_kernel-{_key(compiler)}.so"
    for directory in _build_dirs():
        if (directory / name).exists():
            return directory / name
    last_error = None
    for directory in _build_dirs():
        try:
            directory.mkdir(parents=True, exist_ok=True)
            with tempfile.TemporaryDirectory(dir=directory) as scratch:
                obj, lib = Path(scratch) / "kernel.o", Path(scratch) / name
                for command in (
                    [compiler, *COMPILE_FLAGS, "-c", str(SOURCE), "-o", str(obj)],
                    [compiler, str(obj), "-o", str(lib), *LINK_FLAGS],
                ):
                    subprocess.run(command, check=True, capture_output=True, text=True)
                os.replace(lib, directory / name)  # atomic: concurrent builds cannot clash
            return directory / name
        except subprocess.CalledProcessError as error:
            last = (error.stderr.strip().splitlines() or ["(no message)"])[-1]
            raise RuntimeError(f"building {SOURCE.name} failed: {last}") from None
        except OSError as error:
            last_error = error
    raise RuntimeError(f"no writable directory to build {SOURCE.name} in: {last_error}")


def library():
    """The loaded kernel library, building it if needed; None (see `failure`) if impossible."""
    global _library, _failure
    if _library is None and _failure is None:
        compiler = _compiler()
        if compiler is None:
            _failure = "no C compiler found (set CC)"
            return None
        try:
            lib = ctypes.CDLL(str(_build(compiler)))  # CDLL releases the GIL during calls
        except (RuntimeError, OSError) as error:
            _failure = str(error)
            return None
        lib.masweep_advance.restype = ctypes.c_int
        lib.masweep_advance.argtypes = [
            ctypes.POINTER(_Params),
            ctypes.POINTER(_Pop),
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
                f"kernel.c's structs ({list(sizes)} bytes) differ from compiled.py's ({expected})"
            )
            return None
        _library = lib
    return _library


def failure() -> str | None:
    """Why the kernel library is unavailable (None if it loaded or was not tried)."""
    return _failure


# --- which scenes, and which kernel --------------------------------------------------------


def unsupported(scene) -> str | None:
    """Why the compiled kernel cannot run `scene` (None: it can)."""
    if len(scene.powder) != 1:
        return "it handles one species"
    extra = [name for name in scene.effects if name not in COMPILED_EFFECTS]
    if extra:
        return f"it does not implement effect {extra[0]!r}"
    return None


def choose_kernel(scene) -> str:
    """'compiled' or 'numpy' for `scene`, following `numerics.kernel`."""
    wanted = scene.numerics.kernel
    if wanted == "numpy":
        return "numpy"
    reason = unsupported(scene)
    if reason is None:
        if library() is not None:
            return "compiled"
        reason = f"the C kernel is unavailable: {failure()}"
        if wanted == "auto":
            warnings.warn(
                f"masweep: using the numpy kernel ({reason})", RuntimeWarning, stacklevel=2
            )
    # build_scene refuses 'compiled' for unsupported scenes; a Scene made by hand may not.
    if wanted == "compiled":
        raise RuntimeError(f"numerics.kernel = 'compiled' cannot run this scene: {reason}")
    return "numpy"


# --- driving the kernel ---------------------------------------------------------------------


def _bitgen(generator: np.random.Generator) -> int:
    return generator.bit_generator.ctypes.bit_generator.value


class CompiledStepper:
    """Advances an Engine's population between output times with kernel.c."""

    def __init__(self, engine):
        self.engine = engine
        self.lib = library()
        self.params = _params(engine)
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
            np.log(species["critical_j"])  # critical_j and critical_strain: Fracture.allocate
            + m * np.log(species["strength_coefficient"])
            - np.log(np.pi)
            - 0.5 * np.log(m)
        )
        critical_strain = species["critical_strain"]
    compliance = np.pi if physics.compliance == "printed" else 1.0  # as Coalescence.allocate
    return _Params(
        hardening=scene.has("hardening"),
        welding=scene.has("welding"),
        fracture=scene.has("fracture"),
        lamellae=scene.has("lamellae"),
        pairing=engine.pairing,
        pcg64=type(engine.streams["impacts"].bit_generator) is np.random.PCG64,
        law=LAWS[scene.powder[0].hardness_law],
        exposure=EXPOSURE_MODES[physics.exposure],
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
