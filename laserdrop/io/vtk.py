"""VTK particle files: VTU frames and the PVD index that ParaView opens as a time series.

* ``.vtu`` -- VTK XML UnstructuredGrid, one ``VTK_VERTEX`` cell per particle, point data as given
  (Float64 / Float32 / integer arrays keep their dtype), little endian, ``header_type="UInt64"``.
  Data go either into one raw binary ``<AppendedData>`` block (default, smallest and fastest) or
  inline as base64 (``encoding="base64"``; pure-text XML).  Written by our own fast writer;
  read back by VTK itself (:func:`read_vtu`, PyVista's reader: the one ParaView uses).
* ``.pvd`` -- ParaView collection: one ``<DataSet timestep=... file=...>`` per frame; the timestep is
  the simulated time in seconds, the file name relative to the ``.pvd`` folder.

Every write is atomic (:mod:`laserdrop.io.atomic`).  Coordinates are in metres, all other arrays in
SI units (``density`` kg/m^3, ``pressure`` Pa, ``velocity`` m/s, ``volume`` m^3, ``mass`` kg).
"""

from __future__ import annotations

import base64
import os
import xml.etree.ElementTree as ET
from collections.abc import Mapping
from pathlib import Path
from xml.sax.saxutils import quoteattr

import numpy as np

from .atomic import atomic_path, atomic_write_text

__all__ = ["write_vtu", "read_vtu", "write_pvd", "read_pvd", "frame_fields", "point_data"]

PathLike = str | os.PathLike

_VTK_TYPES: dict[str, str] = {
    "float64": "Float64",
    "float32": "Float32",
    "int8": "Int8",
    "int16": "Int16",
    "int32": "Int32",
    "int64": "Int64",
    "uint8": "UInt8",
    "uint16": "UInt16",
    "uint32": "UInt32",
    "uint64": "UInt64",
}
_VTK_VERTEX = 1


def _as_vtk_array(arr: np.ndarray) -> np.ndarray:
    """Little-endian, C-contiguous copy/view with a dtype VTK knows (bool -> uint8, other -> f64)."""
    arr = np.asarray(arr)
    if arr.dtype == np.bool_:
        arr = arr.astype(np.uint8)
    elif arr.dtype.kind not in "fiu" or arr.dtype.name not in _VTK_TYPES:
        arr = arr.astype(np.float64)
    return np.ascontiguousarray(arr, dtype=arr.dtype.newbyteorder("<"))


def _pad3(arr: np.ndarray) -> np.ndarray:
    """Pad (N, 1) or (N, 2) to (N, 3) with zeros (same dtype)."""
    if arr.shape[1] < 3:
        out = np.zeros((arr.shape[0], 3), dtype=arr.dtype)
        out[:, : arr.shape[1]] = arr
        return out
    return arr


def _point_arrays(point_data: Mapping[str, np.ndarray] | None, n: int) -> list[tuple[str, np.ndarray, int]]:
    """(name, VTK-ready array, components) of every point-data array; (N, 1|2) vectors padded to 3."""
    arrays = []
    for name, values in (point_data or {}).items():
        a = _as_vtk_array(values)
        if a.ndim == 0 or a.shape[0] != n:
            raise ValueError(f"point data {name!r} has shape {a.shape}, expected ({n}, ...)")
        if a.ndim == 1:
            arrays.append((str(name), a, 1))
        elif a.ndim == 2:
            a = _pad3(a)
            arrays.append((str(name), a, a.shape[1]))
        else:
            raise ValueError(f"point data {name!r} must be (N,) or (N, k), got {a.shape}")
    return arrays


class _Blocks:
    """The ``<DataArray>`` tags and, for ``raw``, the appended binary blocks with their offsets."""

    def __init__(self, encoding: str):
        self.encoding, self.blocks, self.offset = encoding, [], 0

    def tag(self, arr: np.ndarray, name: str | None, ncomp: int, extra: str = "") -> str:
        raw = arr.tobytes()
        header = np.uint64(len(raw)).astype("<u8").tobytes()
        attrs = f'type="{_VTK_TYPES[arr.dtype.name]}"'
        if name is not None:
            attrs += f" Name={quoteattr(name)}"
        attrs += f' NumberOfComponents="{ncomp}"{extra}'
        if self.encoding == "raw":
            self.blocks += [header, raw]
            tag = f'<DataArray {attrs} format="appended" offset="{self.offset}"/>'
            self.offset += len(header) + len(raw)
            return tag
        text = base64.b64encode(header + raw).decode("ascii")
        return f'<DataArray {attrs} format="binary">{text}</DataArray>'


def write_vtu(
    path: PathLike,
    positions: np.ndarray,
    point_data: Mapping[str, np.ndarray] | None = None,
    *,
    encoding: str = "raw",
    time: float | None = None,
    field_data: Mapping[str, np.ndarray] | None = None,
) -> Path:
    """Write particles as a VTK XML UnstructuredGrid of vertex cells, atomically.

    ``positions`` (N, dim) [m], dim 1..3 (padded to 3 components with zeros); ``point_data`` name ->
    (N,) scalars or (N, k) vectors (k = 1 or 2 padded to 3), dtype kept (Float64, Float32, ints);
    ``encoding`` ``"raw"`` (binary appended block, default) or ``"base64"`` (inline base64);
    ``time`` [s] optional, stored as field data ``TimeValue`` (ParaView shows it); ``field_data`` more
    field-data arrays, name -> 1D array (e.g. ``MirrorPlanes``: the normal axes of the mirror planes,
    0 = x, of a file that holds only the kept part of a symmetric run).
    """
    if encoding not in ("raw", "base64"):
        raise ValueError(f"encoding must be 'raw' or 'base64', got {encoding!r}")
    pos = np.asarray(positions)
    if pos.ndim == 1:
        pos = pos[:, None]
    if pos.ndim != 2 or not 1 <= pos.shape[1] <= 3:
        raise ValueError(f"positions must have shape (N, 1..3), got {pos.shape}")
    if pos.dtype.kind != "f":
        pos = pos.astype(np.float64)
    n = pos.shape[0]
    pos = _pad3(_as_vtk_array(pos))
    arrays = _point_arrays(point_data, n)
    b = _Blocks(encoding)
    parts = ['<?xml version="1.0"?>\n',
             '<VTKFile type="UnstructuredGrid" version="1.0" byte_order="LittleEndian" header_type="UInt64">\n',
             "<UnstructuredGrid>\n"]
    fd = {} if time is None else {"TimeValue": np.array([float(time)], dtype="<f8")}
    fd.update({k: _as_vtk_array(np.atleast_1d(v)) for k, v in (field_data or {}).items()})
    if fd:
        parts.append("<FieldData>\n" + "".join(b.tag(a, name, 1, f' NumberOfTuples="{a.shape[0]}"') + "\n"
                                                for name, a in fd.items()) + "</FieldData>\n")
    parts.append(f'<Piece NumberOfPoints="{n}" NumberOfCells="{n}">\n<PointData>\n')
    parts += [b.tag(a, name, ncomp) + "\n" for name, a, ncomp in arrays]
    parts.append("</PointData>\n<Points>\n" + b.tag(pos, "Points", 3) + "\n</Points>\n<Cells>\n")
    parts.append(b.tag(np.arange(n, dtype="<i8"), "connectivity", 1) + "\n")
    parts.append(b.tag(np.arange(1, n + 1, dtype="<i8"), "offsets", 1) + "\n")
    parts.append(b.tag(np.full(n, _VTK_VERTEX, dtype=np.uint8), "types", 1) + "\n")
    parts.append("</Cells>\n</Piece>\n</UnstructuredGrid>\n")
    head = "".join(parts).encode("utf-8")
    if encoding == "raw":
        body = [head, b'<AppendedData encoding="raw">\n_', *b.blocks, b"\n</AppendedData>\n</VTKFile>\n"]
    else:
        body = [head, b"</VTKFile>\n"]
    path = Path(path)
    with atomic_path(path) as tmp:
        with open(tmp, "wb") as fh:
            for chunk in body:
                fh.write(chunk)
    return path


def read_vtu(path: PathLike) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    """Read a ``.vtu`` file through VTK (PyVista's reader): ``(positions (N, 3) [m], point_data)``.

    Scalars come back as (N,), vectors as (N, k), with the dtype stored in the file.
    """
    import pyvista as pv

    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"{path}: no such file")
    mesh = pv.read(path)
    point_data = {name: np.array(mesh.point_data[name]) for name in mesh.point_data.keys()}
    return np.array(mesh.points), point_data


def point_data(fields: Mapping[str, np.ndarray], extra: Mapping[str, np.ndarray] | None = None,
               ) -> dict[str, np.ndarray]:
    """VTU point data of a particle state: density, pressure, velocity (3-vector), volume, mass, h
    (+ scene tags ``extra``)."""
    vel = fields["velocity"]
    v3 = np.zeros((vel.shape[0], 3))
    v3[:, : vel.shape[1]] = vel
    out = {"density": fields["density"], "pressure": fields["pressure"], "velocity": v3,
           "volume": fields["volume"], "mass": fields["mass"], "h": fields["h"]}
    out.update(extra or {})
    return out


def frame_fields(path: PathLike, dim: int) -> dict[str, np.ndarray]:
    """A VTU frame as the fields of a particle state (``x`` (N, dim), ``velocity`` (N, dim), scalars, tags)."""
    pos, data = read_vtu(path)
    out = {k: (np.asarray(v, dtype=np.float64) if v.dtype.kind == "f" else v) for k, v in data.items()}
    out["x"] = np.asarray(pos, dtype=np.float64)[:, :dim]
    if "velocity" in out:
        out["velocity"] = out["velocity"].reshape(pos.shape[0], -1)[:, :dim]
    return out


# --------------------------------------------------------------------------------------------------
# PVD
# --------------------------------------------------------------------------------------------------


def write_pvd(path: PathLike, entries: list[tuple[float, str]] | list[tuple[float, PathLike]]) -> Path:
    """Write a ParaView collection file atomically.

    ``entries``: ``(time [s], file name relative to the .pvd folder)`` per frame, in order.
    """
    lines = [
        '<?xml version="1.0"?>',
        '<VTKFile type="Collection" version="0.1" byte_order="LittleEndian">',
        "  <Collection>",
    ]
    for t, name in entries:
        fname = Path(name).as_posix()
        lines.append(f'    <DataSet timestep="{float(t)!r}" group="" part="0" file={quoteattr(fname)}/>')
    lines += ["  </Collection>", "</VTKFile>", ""]
    return atomic_write_text(path, "\n".join(lines))


def read_pvd(path: PathLike) -> list[tuple[float, str]]:
    """Read a ParaView collection: ``[(time [s], file name as written), ...]`` in file order."""
    root = ET.parse(path).getroot()
    out: list[tuple[float, str]] = []
    for ds in root.iter("DataSet"):
        out.append((float(ds.get("timestep", "0")), ds.get("file", "")))
    return out
