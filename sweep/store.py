"""The results of a campaign on disk: one netCDF file per scene, an index and a combined file.

Layout of OUT/<campaign>/:

    scenes/<id>.nc  one scene's dataset (model.engine.run_scene), written atomically; its
                    attribute `wall_time_s` is the engine's time.  The scene files are the
                    truth: everything else here can be rebuilt from them.
    index.csv       one row per scene of the campaign: id, replicate, each axis' SI value and
                    label (`<axis>`, `<axis>_label`), status (done/failed/pending),
                    wall_time_s, d50_final (m), hardness_mean_final (Pa),
                    shape_factor_mean_final, each validity counter's final value, error and
                    traceback.
    campaign.nc     every finished scene combined along the sweep axes (see `combine`).
    run.log         what each run did, with the traceback of every failed scene.

Every file but run.log is written to a temporary file in the same folder and then renamed
over the old one, so a reader (or a run killed at any moment) never sees half a file; stale
temporary files are removed by the next run (`Store.prepare`).
"""

import csv
import fcntl
import json
import os
import threading
import uuid
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from datetime import datetime
from pathlib import Path

import dask
import netCDF4
import numpy as np
import xarray as xr

from model import MODEL_VERSION
from model.parameters import (
    MILL_FIELDS,
    NUMERICS_FIELDS,
    PHYSICS_FIELDS,
    SCENE_FIELDS,
    SPECIES_FIELDS,
)
from sweep.campaign import Axis, Campaign, SceneEntry

#: Trajectories whose final value every summary, index row and report carries.
HEADLINE = ("d50", "hardness_mean", "shape_factor_mean")

#: Dimensions of a scene's own dataset; every other dimension of a campaign file is a sweep.
ENGINE_DIMS = ("time", "species", "size_bin")

TEMPORARY_SUFFIX = ".tmp"

# The HDF5 library under netCDF4 is not thread-safe and xarray only locks single calls, so
# concurrent scenes of the `threads` scheduler crash in it: one file operation at a time.
_NETCDF_LOCK = threading.Lock()


class StoreBusy(Exception):
    """Another run holds the campaign folder."""


# --- summaries ----------------------------------------------------------------------------


@dataclass(frozen=True)
class Validity:
    """The final value of one validity counter, with what it means."""

    name: str
    value: int
    kind: str  # "domain" (the scene left the model's domain) or "information"
    long_name: str


@dataclass(frozen=True)
class SceneSummary:
    """What a finished (or failed) scene reports back: small enough to send between processes."""

    id: str
    status: str  # "done" or "failed"
    wall_time_s: float = float("nan")
    final: dict[str, float] = field(default_factory=dict)  # HEADLINE name -> final value
    validity: tuple[Validity, ...] = ()
    error: str = ""
    traceback: str = ""

    @property
    def domain_exits(self) -> tuple[Validity, ...]:
        return tuple(v for v in self.validity if v.kind == "domain" and v.value > 0)


def summarise(ds: xr.Dataset, scene_id: str, wall_time_s: float) -> SceneSummary:
    final = {name: float(ds[name].values[-1]) for name in HEADLINE if name in ds}
    validity = tuple(
        Validity(
            name,
            int(ds[name].values[-1]),
            ds[name].attrs.get("validity_kind", ""),
            ds[name].attrs.get("long_name", ""),
        )
        for name in ds.data_vars
        if name.startswith("validity_")
    )
    return SceneSummary(scene_id, "done", wall_time_s, final, validity)


def failure(
    scene_id: str, error: BaseException, traceback: str, wall_time_s: float
) -> SceneSummary:
    message = f"{type(error).__name__}: {error}".splitlines()[0]
    return SceneSummary(scene_id, "failed", wall_time_s, error=message, traceback=traceback)


# --- atomic files -------------------------------------------------------------------------


def write_atomically(path: Path, write: Callable[[Path], None]) -> None:
    """Write `path` through `write(temporary)`, then rename: readers see old or new, never half.

    The temporary file lives in the same folder (a rename is only atomic within one file
    system) and has a unique name, so concurrent writers of one scene never collide.  The
    rename alone survives Ctrl-C, kill -9 and dead workers (the operating system still
    writes what the process wrote); files are not fsync'ed, which would cost about 5 ms a
    scene, so after a power cut a file may be damaged: the next run opens every scene file
    and recomputes one that does not open (Store.finished).
    """
    temporary = path.with_name(
        f".{path.name}.{os.getpid()}-{uuid.uuid4().hex[:8]}{TEMPORARY_SUFFIX}"
    )
    try:
        write(temporary)
        os.replace(temporary, path)
    finally:
        temporary.unlink(missing_ok=True)


def write_netcdf(ds: xr.Dataset, path: Path) -> None:
    def write(temporary: Path) -> None:
        # On a dask.distributed worker xarray would guard every variable's write with a
        # cluster-wide lock (a round trip to the scheduler each: ~0.3 s a file); the data are
        # in memory and the file is this task's own, so a local lock is enough.
        with _NETCDF_LOCK, dask.config.set(scheduler="synchronous"):
            ds.to_netcdf(temporary, engine="netcdf4")

    write_atomically(path, write)


def write_scene_netcdf(ds: xr.Dataset, path: Path) -> None:
    """Write one scene's dataset with the netCDF4 library directly, atomically.

    Scene files are small and many, and their writing is most of a campaign's per-scene
    overhead: xarray's general encoding to netCDF-4 (HDF5) costs about 16 ms a file, this
    about 6 ms.  The format is CDF-5 (netCDF's 64-bit data format, no HDF5).  Scene datasets
    hold only float and integer arrays and string coordinates, all in memory, so the encoding
    they need is short: strings as UTF-8 character arrays (xarray's `_Encoding`) and
    non-dimension coordinates named in each variable's `coordinates` attribute.  xarray
    reads the file back identical (tests/test_store.py).
    """

    def write(temporary: Path) -> None:
        with _NETCDF_LOCK, netCDF4.Dataset(temporary, "w", format="NETCDF3_64BIT_DATA") as nc:
            nc.set_auto_maskandscale(False)
            for dim, size in ds.sizes.items():
                nc.createDimension(dim, size)
            auxiliary = [name for name in ds.coords if name not in ds.dims]
            for name, var in {**ds.coords, **ds.data_vars}.items():
                attrs = dict(var.attrs)
                _write_values(nc, name, var, attrs)
                linked = [c for c in auxiliary if c != name and set(ds[c].dims) <= set(var.dims)]
                if name in ds.data_vars and linked:
                    attrs["coordinates"] = " ".join(linked)
                nc[name].setncatts(attrs)
            nc.setncatts(dict(ds.attrs))

    write_atomically(path, write)


def _write_values(nc, name: str, var: xr.DataArray, attrs: dict) -> None:
    values = var.values
    if values.dtype.kind in "UO":  # text: a character array with a length dimension
        encoded = np.char.encode(values.astype(str), "utf-8")
        width = max(encoded.dtype.itemsize, 1)
        nc.createDimension(f"{name}_strlen", width)
        target = nc.createVariable(name, "S1", var.dims + (f"{name}_strlen",))
        target[:] = netCDF4.stringtochar(encoded.astype(f"S{width}"))
        attrs["_Encoding"] = "utf-8"
    else:
        nc.createVariable(name, values.dtype, var.dims)[:] = values


def load_netcdf(path: Path) -> xr.Dataset:
    """A netCDF file read into memory (and closed)."""
    with _NETCDF_LOCK:
        return xr.load_dataset(path, engine="netcdf4")


def remove_temporaries(folder: Path) -> list[Path]:
    stale = sorted(folder.glob(f".*{TEMPORARY_SUFFIX}"))
    for path in stale:
        path.unlink(missing_ok=True)
    return stale


# --- labels -------------------------------------------------------------------------------


def describe_entry(campaign: Campaign, entry: SceneEntry) -> str:
    parts = [f"{name}={label}" for name, label in entry.labels.items()]
    if campaign.replicates > 1:
        parts.append(f"replicate={entry.replicate}")
    return ", ".join(parts)


# --- the store ----------------------------------------------------------------------------


@dataclass(frozen=True)
class Store:
    """The folder OUT/<campaign> and the files in it."""

    root: Path

    @classmethod
    def for_campaign(cls, out: Path, campaign: Campaign) -> "Store":
        return cls(Path(out).absolute() / campaign.name)  # absolute: workers may run elsewhere

    @property
    def scenes(self) -> Path:
        return self.root / "scenes"

    @property
    def index_path(self) -> Path:
        return self.root / "index.csv"

    @property
    def campaign_path(self) -> Path:
        return self.root / "campaign.nc"

    @property
    def log_path(self) -> Path:
        return self.root / "run.log"

    def scene_path(self, scene_id: str) -> Path:
        return self.scenes / f"{scene_id}.nc"

    def read_summary(self, scene_id: str) -> SceneSummary | None:
        """The summary of a finished scene, or None if its file is missing or unreadable."""
        path = self.scene_path(scene_id)
        if not path.exists():
            return None
        try:
            ds = load_netcdf(path)
        except Exception:  # any failure to open means "not cleanly finished": recompute it
            return None
        if ds.attrs.get("scene_id") != scene_id:
            return None
        return summarise(ds, scene_id, float(ds.attrs.get("wall_time_s", float("nan"))))

    def finished(self, campaign: Campaign) -> dict[str, SceneSummary]:
        """Summaries of the campaign's scenes whose file exists and opens cleanly (read only)."""
        found = {}
        for scene_id in unique_ids(campaign):
            summary = self.read_summary(scene_id)
            if summary is not None:
                found[scene_id] = summary
        return found

    def prepare(self, recompute: Iterable[str]) -> "RunLock":
        """Create the folders, take the run lock, clear stale temporaries and scenes to redo."""
        self.scenes.mkdir(parents=True, exist_ok=True)
        lock = RunLock(self.root / ".lock")
        remove_temporaries(self.scenes)
        remove_temporaries(self.root)
        for scene_id in recompute:  # a corrupt file, or --fresh: never mix old and new results
            self.scene_path(scene_id).unlink(missing_ok=True)
        return lock

    def log(self, message: str) -> None:
        stamp = datetime.now().isoformat(timespec="seconds")
        with open(self.log_path, "a", encoding="utf-8") as log:
            log.write(f"{stamp} {message.rstrip()}\n")

    def write_index(self, campaign: Campaign, summaries: dict[str, SceneSummary]) -> None:
        rows = index_rows(campaign, summaries)
        columns = index_columns(campaign, summaries)

        def write(temporary: Path) -> None:
            with open(temporary, "w", newline="", encoding="utf-8") as handle:
                writer = csv.DictWriter(handle, fieldnames=columns)
                writer.writeheader()
                writer.writerows(rows)

        write_atomically(self.index_path, write)

    def write_campaign(self, campaign: Campaign, done: Iterable[str]) -> Path | None:
        """Combine the finished scenes into campaign.nc; None (and no file) if none finished."""
        datasets = {scene_id: load_netcdf(self.scene_path(scene_id)) for scene_id in done}
        if not datasets:
            self.campaign_path.unlink(missing_ok=True)  # it would describe other scenes
            return None
        write_netcdf(combine(campaign, datasets), self.campaign_path)
        return self.campaign_path


class RunLock:
    """An exclusive lock on a campaign folder, released when closed or when the process dies."""

    def __init__(self, path: Path):
        self._handle = open(path, "w")  # held open for the whole run
        try:
            fcntl.flock(self._handle, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            self._handle.close()
            raise StoreBusy(f"another masweep run is using {path.parent}") from None

    def close(self) -> None:
        self._handle.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


def unique_ids(campaign: Campaign) -> list[str]:
    """Scene ids in campaign order, each once (two entries may resolve to one scene)."""
    return list(dict.fromkeys(entry.id for entry in campaign.scenes))


# --- index.csv ----------------------------------------------------------------------------


def index_columns(campaign: Campaign, summaries: dict[str, SceneSummary]) -> list[str]:
    axes = [column for axis in campaign.axes for column in (axis.name, f"{axis.name}_label")]
    counters = sorted({v.name for s in summaries.values() for v in s.validity})
    finals = [f"{name}_final" for name in HEADLINE]
    return [
        "id",
        "replicate",
        *axes,
        "status",
        "wall_time_s",
        *finals,
        *counters,
        "error",
        "traceback",
    ]


def index_rows(campaign: Campaign, summaries: dict[str, SceneSummary]) -> list[dict]:
    rows = []
    for entry in campaign.scenes:
        summary = summaries.get(entry.id)
        row = {"id": entry.id, "replicate": entry.replicate, "status": "pending"}
        for axis in campaign.axes:
            row[axis.name] = entry.coords[axis.name]
            row[f"{axis.name}_label"] = entry.labels[axis.name]
        if summary is not None:
            row.update(
                status=summary.status,
                wall_time_s=summary.wall_time_s,
                error=summary.error,
                traceback=summary.traceback,
            )
            row.update({f"{name}_final": value for name, value in summary.final.items()})
            row.update({v.name: v.value for v in summary.validity})
        rows.append(row)
    return rows


def read_index(root: Path) -> list[dict]:
    """The rows of index.csv, with `status` corrected to "done" where the scene file exists.

    A run killed between a scene finishing and the next index rewrite leaves it "pending"
    in index.csv; its file tells the truth.
    """
    root = Path(root)
    with open(root / "index.csv", newline="", encoding="utf-8") as handle:
        rows = list(csv.DictReader(handle))
    for row in rows:
        if row["status"] == "pending" and (root / "scenes" / f"{row['id']}.nc").exists():
            row["status"] = "done"
    return rows


# --- campaign.nc --------------------------------------------------------------------------


@dataclass(frozen=True)
class Layout:
    """Where each scene lies in the combined dataset: its sweep dimensions and coordinates."""

    dims: tuple[str, ...]
    shape: tuple[int, ...]
    coords: dict
    positions: dict[str, list[tuple[int, ...]]]  # scene id -> its index tuples (usually one)


def layout(campaign: Campaign) -> Layout:
    """Factorial: one dimension per axis; zipped: one `scene` dimension; then `replicate`."""
    replicates = sorted({entry.replicate for entry in campaign.scenes})
    with_replicates = campaign.replicates > 1
    if campaign.zipped:
        dims, shape, coords, point = _zipped_layout(campaign)
    else:
        dims, shape, coords, point = _factorial_layout(campaign)
    if with_replicates:
        dims, shape = (*dims, "replicate"), (*shape, len(replicates))
        coords["replicate"] = (
            "replicate",
            np.array(replicates),
            {"long_name": "replicate (independent random numbers)"},
        )
    positions: dict[str, list[tuple[int, ...]]] = {}
    ids = np.full(shape, "", dtype=object)
    for entry in campaign.scenes:
        position = point(entry)
        if with_replicates:
            position = (*position, replicates.index(entry.replicate))
        positions.setdefault(entry.id, []).append(position)
        ids[position] = entry.id
    coords["scene_id"] = (dims, ids.astype(str), {"long_name": "scene id (file scenes/<id>.nc)"})
    return Layout(dims, shape, coords, positions)


def _factorial_layout(campaign: Campaign):
    axes = campaign.axes
    coords = {}
    for axis in axes:
        coords[axis.name] = (axis.name, _axis_values(axis), axis_attrs(axis))
        coords[f"{axis.name}_label"] = (
            axis.name,
            np.array(axis.labels, dtype=str),
            _label_attrs(axis),
        )

    def point(entry):
        return tuple(axis.values.index(entry.coords[axis.name]) for axis in axes)

    return tuple(a.name for a in axes), tuple(len(a.values) for a in axes), coords, point


def _zipped_layout(campaign: Campaign):
    axes = campaign.axes

    def key(entry):
        return tuple(entry.coords[a.name] for a in axes)

    points: dict[tuple, SceneEntry] = {}  # each point of the sweep: its first entry
    for entry in campaign.scenes:
        points.setdefault(key(entry), entry)
    order = {point: i for i, point in enumerate(points)}
    coords = {
        "scene": ("scene", np.arange(len(points)), {"long_name": "scene (point of the sweep)"})
    }
    for axis in axes:
        values = [entry.coords[axis.name] for entry in points.values()]
        labels = [entry.labels[axis.name] for entry in points.values()]
        coords[axis.name] = ("scene", _as_array(values, axis), axis_attrs(axis))
        coords[f"{axis.name}_label"] = ("scene", np.array(labels, dtype=str), _label_attrs(axis))

    def point(entry):
        return (order[key(entry)],)

    return ("scene",), (len(points),), coords, point


def _axis_values(axis: Axis) -> np.ndarray:
    return _as_array(list(axis.values), axis)


def _as_array(values: list, axis: Axis) -> np.ndarray:
    return np.array(values, dtype=str if axis.units is None else float)


def _label_attrs(axis: Axis) -> dict:
    return {"long_name": f"{axis.name} as written in the campaign file"}


def axis_attrs(axis: Axis) -> dict:
    attrs = {"long_name": f"{_field_doc(axis.path)} ({axis.path})", "campaign_path": axis.path}
    if axis.units is not None:
        attrs["units"] = axis.units
    return attrs


def _field_doc(path: str) -> str:
    """The parameter table's description of a sweep path such as 'powder.Cu.particle_radius'."""
    parts = path.split(".")
    tables = {
        "mill": MILL_FIELDS,
        "numerics": NUMERICS_FIELDS,
        "physics": PHYSICS_FIELDS,
        "powder": SPECIES_FIELDS,
    }
    name = parts[-1]
    if parts[0] == "effects":
        return "effects switched on"
    table = tables.get(parts[0], SCENE_FIELDS)
    return table[name].doc if name in table else name


def combine(campaign: Campaign, datasets: dict[str, xr.Dataset]) -> xr.Dataset:
    """One dataset of every finished scene, indexed by the sweep.

    Dimensions: the sweep (`layout`), then the engine's (time, species, size_bin).  Scenes
    are placed by their coordinates, never by the order they finished in, so the result is
    the same whatever ran them.  Engine coordinates are the union over the scenes (times
    differ when milling_time or output_interval is swept); a value a scene lacks (a
    variable its effects do not produce, a time past its end, a scene not finished) is NaN,
    and such a variable is stored as float64.
    """
    where = layout(campaign)
    first = next(iter(datasets.values()))
    engine_index = {dim: _union(datasets, dim) for dim in ENGINE_DIMS if dim in first.dims}
    variables = {}
    for name in _variable_names(datasets):
        variables[name] = _combined_variable(name, where, engine_index, datasets)
    coords = dict(where.coords)
    kernels = np.full(where.shape, "", dtype=object)  # "" where a scene has not finished
    for scene_id, ds in datasets.items():
        for position in where.positions[scene_id]:
            kernels[position] = ds.attrs.get("kernel", "")
    coords["kernel"] = (
        where.dims,
        kernels.astype(str),
        {"long_name": "time-step kernel that ran the scene (numerics.kernel: compiled or numpy)"},
    )
    for dim, values in engine_index.items():
        coords[dim] = (dim, values, first[dim].attrs)
    for name, coord in first.coords.items():  # e.g. size_bin_lower: fixed by the engine
        if name not in engine_index:
            coords[name] = coord.reindex({d: engine_index[d] for d in coord.dims})
    return xr.Dataset(variables, coords=coords, attrs=campaign_attrs(campaign, where.dims))


def _union(datasets: dict[str, xr.Dataset], dim: str) -> np.ndarray:
    arrays = [ds[dim].values for ds in datasets.values() if dim in ds.dims]
    if dim == "time":
        return np.unique(np.concatenate(arrays))
    return np.array(
        list(dict.fromkeys(v for a in arrays for v in a.tolist())), dtype=arrays[0].dtype
    )


def _variable_names(datasets: dict[str, xr.Dataset]) -> list[str]:
    return list(dict.fromkeys(name for ds in datasets.values() for name in ds.data_vars))


def _combined_variable(name, where: Layout, engine_index: dict, datasets: dict):
    holders = {scene_id: ds[name] for scene_id, ds in datasets.items() if name in ds}
    template = next(iter(holders.values()))
    dims = (*where.dims, *template.dims)
    shape = (*where.shape, *(len(engine_index[d]) for d in template.dims))
    parts = []
    for scene_id, array in holders.items():
        index = np.ix_(*(_positions_in(engine_index[d], array[d].values) for d in template.dims))
        parts.extend((position, index, array.values) for position in where.positions[scene_id])
    complete = len(parts) == int(np.prod(where.shape)) and all(
        array.shape == shape[len(where.dims) :] for array in holders.values()
    )
    data = np.empty(shape, template.dtype) if complete else np.full(shape, np.nan)
    for position, index, values in parts:
        data[position][index] = values
    return dims, data, dict(template.attrs)


def _positions_in(union: np.ndarray, values: np.ndarray) -> np.ndarray:
    lookup = {v: i for i, v in enumerate(union.tolist())}
    return np.array([lookup[v] for v in values.tolist()], dtype=int)


def campaign_attrs(campaign: Campaign, sweep_dims: tuple[str, ...]) -> dict:
    effects = sorted({" ".join(entry.scene.effects) for entry in campaign.scenes})
    return {
        "title": f"masweep campaign {campaign.name}",
        "campaign": campaign.name,
        "description": campaign.description,
        "campaign_file": str(campaign.path),
        "campaign_text": campaign.text,
        "model_version": MODEL_VERSION,
        "effects": effects[0] if len(effects) == 1 else " | ".join(effects),
        "seed": campaign.seed,
        "replicates": campaign.replicates,
        "common_random_numbers": int(campaign.common_random_numbers),
        "axes": " ".join(axis.name for axis in campaign.axes),
        "sweep_dims": " ".join(sweep_dims),
        "axis_paths": json.dumps({axis.name: axis.path for axis in campaign.axes}),
        "Conventions": "CF-1.10",
    }


def open_campaign(out_dir) -> xr.Dataset:
    """The combined dataset of a campaign, in memory: pass OUT/<campaign> or its campaign.nc."""
    path = Path(out_dir)
    if path.is_dir():
        path = path / "campaign.nc"
    return load_netcdf(path)


def final(da: xr.DataArray) -> xr.DataArray:
    """The last recorded value along time of each scene (NaN where a scene has none).

    Scenes of a campaign with a swept milling time end at different times; the later
    times are NaN for the shorter ones, so "final" is the last non-NaN value.
    """
    if "time" not in da.dims:
        return da
    values = np.moveaxis(da.values, da.get_axis_num("time"), -1)
    recorded = ~np.isnan(values) if values.dtype.kind == "f" else np.ones(values.shape, bool)
    last = values.shape[-1] - 1 - np.argmax(recorded[..., ::-1], axis=-1)
    picked = np.take_along_axis(values, last[..., None], axis=-1)[..., 0]
    picked = np.where(recorded.any(axis=-1), picked, np.nan) if values.dtype.kind == "f" else picked
    dims = [d for d in da.dims if d != "time"]
    coords = {name: c for name, c in da.coords.items() if "time" not in c.dims}
    return xr.DataArray(picked, dims=dims, coords=coords, attrs=da.attrs, name=da.name)
