"""Reads one frame of an isph run (a binary VTU under RUN_DIR/particles/) into numpy arrays,
for the scripts beside this one."""

import vtk
from vtk.util.numpy_support import vtk_to_numpy


def frame_arrays(path, names):
    """The frame's 2D positions under "position" and the point arrays `names`."""
    reader = vtk.vtkXMLUnstructuredGridReader()
    reader.SetFileName(path)
    reader.Update()
    grid = reader.GetOutput()
    data = grid.GetPointData()
    arrays = {"position": vtk_to_numpy(grid.GetPoints().GetData())[:, :2]}
    for name in names:
        arrays[name] = vtk_to_numpy(data.GetArray(name))
    return arrays
