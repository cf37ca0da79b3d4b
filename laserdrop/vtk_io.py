"""VTK particle files (ParaView/meshio readable) and atomic file writes.

Files written here:

* ``.vtu`` -- VTK XML UnstructuredGrid, one ``VTK_VERTEX`` cell per particle, point data as given
  (Float64 / Float32 / integer arrays keep their dtype), little endian, ``header_type="UInt64"``.
  Data go either into one raw binary ``<AppendedData>`` block (default, smallest and fastest) or
  inline as base64 (``encoding="base64"``; pure-text XML).
* ``.pvd`` -- ParaView collection: one ``<DataSet timestep=... file=...>`` per frame; the timestep is
  the simulated time in seconds, the file name relative to the ``.pvd`` folder.

Every write is atomic: the data go to a temporary file in the destination folder (name
``.<name>.<random>.tmp<suffix>``, so tools that infer the format from the extension still work),
which then replaces the destination with ``os.replace``.  A reader never sees a half-written file,
and a writer that raises leaves the old file (or no file) and no temporary behind.

Coordinates are in metres, all other arrays in SI units (the names carry no unit; see the
point-data conventions of the simulation: ``density`` kg/m^3, ``pressure`` Pa, ``velocity`` m/s,
``volume`` m^3, ``mass`` kg).
"""

from __future__ import annotations

import base64
import functools
import os
import re
import shutil
import tempfile
import xml.etree.ElementTree as ET
from collections.abc import Iterator, Mapping
from contextlib import contextmanager
from pathlib import Path
from xml.sax.saxutils import quoteattr

import numpy as np

__all__ = [
    "atomic_path",
    "atomic_write_bytes",
    "atomic_write_text",
    "atomic_copy",
    "write_vtu",
    "read_vtu",
    "write_pvd",
    "read_pvd",
]

PathLike = str | os.PathLike

# --------------------------------------------------------------------------------------------------
# atomic writes
# --------------------------------------------------------------------------------------------------


@functools.lru_cache(maxsize=1)
def _file_mode() -> int:
    """Permission bits a plain ``open(..., 'w')`` would give (0o666 minus the umask)."""
    mask = os.umask(0o022)
    os.umask(mask)
    return 0o666 & ~mask


@contextmanager
def atomic_path(path: PathLike) -> Iterator[Path]:
    """Yield a temporary path next to ``path``; on clean exit it replaces ``path`` atomically.

    The temporary name keeps the suffix of ``path`` (``.x.png.k3j2.tmp.png``) so writers that pick
    the format from the extension (matplotlib, imageio) work.  If the body raises, the temporary
    file is removed and ``path`` is left untouched.
    """
    path = Path(path)
    folder = path.parent if str(path.parent) else Path(".")
    fd, tmp_name = tempfile.mkstemp(prefix=f".{path.name}.", suffix=f".tmp{path.suffix}", dir=folder)
    os.close(fd)
    tmp = Path(tmp_name)
    try:
        yield tmp
        os.chmod(tmp, _file_mode())
        os.replace(tmp, path)
    except BaseException:
        try:
            tmp.unlink()
        except FileNotFoundError:
            pass
        raise


def atomic_write_bytes(path: PathLike, data: bytes | bytearray | memoryview, *, fsync: bool = False) -> Path:
    """Write ``data`` to ``path`` atomically (temporary file in the same folder + ``os.replace``).

    ``fsync=True`` also flushes the data to disk before the rename (slower; for checkpoints).
    """
    path = Path(path)
    with atomic_path(path) as tmp:
        with open(tmp, "wb") as fh:
            fh.write(data)
            if fsync:
                fh.flush()
                os.fsync(fh.fileno())
    return path


def atomic_write_text(path: PathLike, text: str, *, encoding: str = "utf-8", fsync: bool = False) -> Path:
    """Write ``text`` to ``path`` atomically (see :func:`atomic_write_bytes`)."""
    return atomic_write_bytes(path, text.encode(encoding), fsync=fsync)


def atomic_copy(src: PathLike, dst: PathLike) -> Path:
    """Copy the file ``src`` to ``dst`` atomically (``dst`` is never seen half copied)."""
    dst = Path(dst)
    with atomic_path(dst) as tmp:
        shutil.copyfile(src, tmp)
    return dst


# --------------------------------------------------------------------------------------------------
# VTU
# --------------------------------------------------------------------------------------------------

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
_NP_TYPES: dict[str, str] = {v: k for k, v in _VTK_TYPES.items()}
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


def write_vtu(
    path: PathLike,
    positions: np.ndarray,
    point_data: Mapping[str, np.ndarray] | None = None,
    *,
    encoding: str = "raw",
    time: float | None = None,
) -> Path:
    """Write particles as a VTK XML UnstructuredGrid of vertex cells, atomically.

    Parameters
    ----------
    path: destination ``.vtu`` file.
    positions: (N, dim) particle coordinates [m], dim 1..3 (padded to 3 components with zeros).
    point_data: name -> array; (N,) scalars; (N, k) vectors, k = 1 or 2 padded to 3 components,
        k >= 3 written with ``NumberOfComponents=k``.  The dtype is kept (Float64, Float32, ints).
    encoding: ``"raw"`` (binary appended block, default) or ``"base64"`` (inline base64).
    time: optional simulated time [s], stored as field data ``TimeValue`` (ParaView shows it).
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

    arrays: list[tuple[str, np.ndarray, int]] = []  # (name, data, components)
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

    conn = np.arange(n, dtype="<i8")
    offs = np.arange(1, n + 1, dtype="<i8")
    types = np.full(n, _VTK_VERTEX, dtype=np.uint8)

    blocks: list[bytes] = []
    offset = 0

    def data_array(arr: np.ndarray, name: str | None, ncomp: int, extra: str = "") -> str:
        nonlocal offset
        raw = arr.tobytes()
        header = np.uint64(len(raw)).astype("<u8").tobytes()
        attrs = f'type="{_VTK_TYPES[arr.dtype.name]}"'
        if name is not None:
            attrs += f" Name={quoteattr(name)}"
        attrs += f' NumberOfComponents="{ncomp}"{extra}'
        if encoding == "raw":
            blocks.append(header)
            blocks.append(raw)
            tag = f'<DataArray {attrs} format="appended" offset="{offset}"/>'
            offset += len(header) + len(raw)
            return tag
        text = base64.b64encode(header + raw).decode("ascii")
        return f'<DataArray {attrs} format="binary">{text}</DataArray>'

    parts = [
        '<?xml version="1.0"?>\n',
        '<VTKFile type="UnstructuredGrid" version="1.0" byte_order="LittleEndian" header_type="UInt64">\n',
        "<UnstructuredGrid>\n",
    ]
    if time is not None:
        parts.append("<FieldData>\n")
        parts.append(
            data_array(np.array([float(time)], dtype="<f8"), "TimeValue", 1, ' NumberOfTuples="1"') + "\n"
        )
        parts.append("</FieldData>\n")
    parts.append(f'<Piece NumberOfPoints="{n}" NumberOfCells="{n}">\n')
    parts.append("<PointData>\n")
    for name, a, ncomp in arrays:
        parts.append(data_array(a, name, ncomp) + "\n")
    parts.append("</PointData>\n<Points>\n")
    parts.append(data_array(pos, "Points", 3) + "\n")
    parts.append("</Points>\n<Cells>\n")
    parts.append(data_array(conn, "connectivity", 1) + "\n")
    parts.append(data_array(offs, "offsets", 1) + "\n")
    parts.append(data_array(types, "types", 1) + "\n")
    parts.append("</Cells>\n</Piece>\n</UnstructuredGrid>\n")
    head = "".join(parts).encode("utf-8")
    if encoding == "raw":
        body = [head, b'<AppendedData encoding="raw">\n_', *blocks, b"\n</AppendedData>\n</VTKFile>\n"]
    else:
        body = [head, b"</VTKFile>\n"]
    path = Path(path)
    with atomic_path(path) as tmp:
        with open(tmp, "wb") as fh:
            for chunk in body:
                fh.write(chunk)
    return path


_APPENDED_RE = re.compile(rb"<AppendedData\b([^>]*)>")


def _decode_array(
    el: ET.Element,
    appended: bytes | None,
    appended_encoding: str,
    header_dtype: np.dtype,
    byte_order: str,
) -> np.ndarray:
    """Decode one ``<DataArray>`` (ascii, inline base64 or appended raw/base64, uncompressed)."""
    vtk_type = el.get("type", "Float64")
    if vtk_type not in _NP_TYPES:
        raise ValueError(f"unsupported VTK data type {vtk_type!r}")
    dtype = np.dtype(_NP_TYPES[vtk_type]).newbyteorder(byte_order)
    ncomp = int(el.get("NumberOfComponents", "1"))
    fmt = el.get("format", "ascii")
    hsize = header_dtype.itemsize
    if fmt == "ascii":
        arr = np.array((el.text or "").split(), dtype=dtype.newbyteorder("="))
    elif fmt == "binary":
        raw = base64.b64decode("".join((el.text or "").split()))
        nbytes = int(np.frombuffer(raw[:hsize], dtype=header_dtype)[0])
        arr = np.frombuffer(raw[hsize : hsize + nbytes], dtype=dtype)
    elif fmt == "appended":
        if appended is None:
            raise ValueError("DataArray refers to AppendedData but the file has none")
        off = int(el.get("offset", "0"))
        if appended_encoding == "raw":
            nbytes = int(np.frombuffer(appended[off : off + hsize], dtype=header_dtype)[0])
            arr = np.frombuffer(appended[off + hsize : off + hsize + nbytes], dtype=dtype)
        else:  # base64 appended: header and data encoded separately
            hlen = 4 * ((hsize + 2) // 3)
            nbytes = int(np.frombuffer(base64.b64decode(appended[off : off + hlen]), dtype=header_dtype)[0])
            dlen = 4 * ((nbytes + 2) // 3)
            arr = np.frombuffer(base64.b64decode(appended[off + hlen : off + hlen + dlen]), dtype=dtype)
    else:
        raise ValueError(f"unsupported DataArray format {fmt!r}")
    arr = arr.astype(dtype.newbyteorder("="), copy=True)
    return arr.reshape(-1, ncomp) if ncomp > 1 else arr


def read_vtu(path: PathLike) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    """Read a ``.vtu`` written by :func:`write_vtu` (uncompressed VTK XML UnstructuredGrid).

    Returns ``(positions (N, 3), point_data)``; scalars come back as (N,), vectors as (N, k) with
    the dtype stored in the file.  Compressed files (``compressor=...``) are not supported: use
    meshio for those.  Field data (``TimeValue``) is not returned.
    """
    data = Path(path).read_bytes()
    appended: bytes | None = None
    appended_encoding = "raw"
    m = _APPENDED_RE.search(data)
    if m is not None:
        enc = re.search(rb'encoding\s*=\s*"([^"]*)"', m.group(1))
        appended_encoding = enc.group(1).decode() if enc else "raw"
        start = data.index(b"_", m.end()) + 1
        appended = data[start:]
        xml_text = data[: m.start()] + b"</VTKFile>"
    else:
        xml_text = data
    root = ET.fromstring(xml_text)
    if root.get("type") != "UnstructuredGrid":
        raise ValueError(f"{path}: not a VTK UnstructuredGrid file (type={root.get('type')!r})")
    if root.get("compressor"):
        raise ValueError(f"{path}: compressed VTU ({root.get('compressor')}) is not supported")
    byte_order = "<" if root.get("byte_order", "LittleEndian") == "LittleEndian" else ">"
    header_dtype = np.dtype(_NP_TYPES[root.get("header_type", "UInt32")]).newbyteorder(byte_order)
    piece = root.find("UnstructuredGrid/Piece")
    if piece is None:
        raise ValueError(f"{path}: no <Piece> element")

    def decode(el: ET.Element) -> np.ndarray:
        return _decode_array(el, appended, appended_encoding, header_dtype, byte_order)

    pts_el = piece.find("Points/DataArray")
    if pts_el is None:
        raise ValueError(f"{path}: no <Points> array")
    pos = decode(pts_el).reshape(-1, 3)
    point_data: dict[str, np.ndarray] = {}
    for el in piece.findall("PointData/DataArray"):
        point_data[el.get("Name", f"array{len(point_data)}")] = decode(el)
    return pos, point_data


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
