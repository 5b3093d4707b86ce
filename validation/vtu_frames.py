"""Reads one frame of an isph run (a binary VTU under RUN_DIR/particles/) into numpy arrays,
for the scripts beside this one. Uses VTK's own reader where `vtk` is installed, else reads the
format isph writes (inline base64, a UInt64 byte count before each array, little endian) with
numpy alone."""

import base64
import xml.etree.ElementTree as ET

import numpy as np

try:
    import vtk
    from vtk.util.numpy_support import vtk_to_numpy
except ImportError:
    vtk = None

# The DataArray types isph writes.
DTYPES = {"Float64": "<f8", "Float32": "<f4", "Int64": "<i8", "Int32": "<i4", "UInt8": "u1"}


def decode_array(element):
    """The values of one inline-binary DataArray, one row per point."""
    raw = base64.b64decode(element.text.strip())
    count = int(np.frombuffer(raw[:8], "<u8")[0])
    if count != len(raw) - 8:
        raise ValueError(f"DataArray {element.get('Name')}: header says {count} bytes, has {len(raw) - 8}")
    values = np.frombuffer(raw[8:], DTYPES[element.get("type")])
    comps = int(element.get("NumberOfComponents", "1"))
    return values.reshape(-1, comps) if comps > 1 else values


def frame_arrays_numpy(path, names):
    """`frame_arrays` without VTK."""
    piece = ET.parse(path).getroot().find("UnstructuredGrid/Piece")
    arrays = {"position": decode_array(piece.find("Points/DataArray"))[:, :2]}
    by_name = {a.get("Name"): a for a in piece.find("PointData")}
    for name in names:
        arrays[name] = decode_array(by_name[name])
    return arrays


def frame_arrays(path, names):
    """The frame's 2D positions under "position" and the point arrays `names`."""
    if vtk is None:
        return frame_arrays_numpy(path, names)
    reader = vtk.vtkXMLUnstructuredGridReader()
    reader.SetFileName(path)
    reader.Update()
    grid = reader.GetOutput()
    data = grid.GetPointData()
    arrays = {"position": vtk_to_numpy(grid.GetPoints().GetData())[:, :2]}
    for name in names:
        arrays[name] = vtk_to_numpy(data.GetArray(name))
    return arrays
