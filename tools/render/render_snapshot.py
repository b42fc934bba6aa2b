#!/usr/bin/python3
"""Renders a granite run's last particle snapshot offscreen with VTK (Debian's
python3-vtk9) to a PNG: spheres of the particles' radii coloured by layer, the walls as
dark lines, a white background; prints how it was made.

    /usr/bin/python3 tools/render/render_snapshot.py RUN_DIR OUT.png [WIDTH HEIGHT]

On a machine without a display, run it under xvfb-run (Debian's xvfb) if VTK's
offscreen window needs an X server: xvfb-run -a /usr/bin/python3 tools/render/...
"""
import colorsys
import os
import sys
import xml.etree.ElementTree as ET

import vtk


def last_frame(run_dir):
    sets = ET.parse(os.path.join(run_dir, "particles.pvd")).getroot().iter("DataSet")
    last = list(sets)[-1]
    return os.path.join(run_dir, last.get("file")), float(last.get("timestep"))


def reader(path):
    r = vtk.vtkXMLPolyDataReader()
    r.SetFileName(path)
    r.Update()
    return r.GetOutput()


def layer_colours(nlayers):
    """Distinct colours a layer each (hue steps, alternating lightness)."""
    lut = vtk.vtkLookupTable()
    lut.SetNumberOfTableValues(max(nlayers, 1))
    for k in range(max(nlayers, 1)):
        c = colorsys.hsv_to_rgb(k / max(nlayers, 1), 0.75, 0.95 if k % 2 else 0.7)
        lut.SetTableValue(k, c[0], c[1], c[2], 1.0)
    lut.SetTableRange(0, max(nlayers - 1, 1))
    lut.Build()
    return lut


def main(argv):
    if len(argv) < 3:
        sys.exit(__doc__)
    run_dir, out = argv[1], argv[2]
    w, h = (int(argv[3]), int(argv[4])) if len(argv) > 4 else (1200, 700)
    path, t = last_frame(run_dir)
    pts = reader(path)
    layer = pts.GetPointData().GetArray("layer")
    nlayers = int(layer.GetRange()[1]) + 1
    pts.GetPointData().SetActiveScalars("radius")   # the glyphs' scale
    sphere = vtk.vtkSphereSource()
    sphere.SetRadius(1.0)   # scaled by the radius array: a sphere of the particle's radius
    sphere.SetThetaResolution(12)
    sphere.SetPhiResolution(8)
    mapper = vtk.vtkGlyph3DMapper()
    mapper.SetInputData(pts)
    mapper.SetSourceConnection(sphere.GetOutputPort())
    mapper.SetScaleArray("radius")
    mapper.SetScaleModeToScaleByMagnitude()
    mapper.SetScalarModeToUsePointFieldData()
    mapper.SelectColorArray("layer")
    mapper.SetLookupTable(layer_colours(nlayers))
    mapper.SetScalarRange(0, max(nlayers - 1, 1))
    actor = vtk.vtkActor()
    actor.SetMapper(mapper)
    ren = vtk.vtkRenderer()
    ren.SetBackground(1, 1, 1)
    ren.AddActor(actor)
    walls = os.path.join(run_dir, "walls.vtp")
    if os.path.exists(walls):
        wm = vtk.vtkPolyDataMapper()
        wm.SetInputData(reader(walls))
        wm.ScalarVisibilityOff()
        wa = vtk.vtkActor()
        wa.SetMapper(wm)
        wa.GetProperty().SetColor(0.15, 0.15, 0.15)
        wa.GetProperty().SetLineWidth(4)
        ren.AddActor(wa)
    win = vtk.vtkRenderWindow()
    win.SetOffScreenRendering(1)
    win.SetSize(w, h)
    win.AddRenderer(ren)
    ren.ResetCamera()
    ren.GetActiveCamera().Zoom(1.15)
    win.Render()
    grab = vtk.vtkWindowToImageFilter()
    grab.SetInput(win)
    grab.Update()
    png = vtk.vtkPNGWriter()
    png.SetFileName(out)
    png.SetInputConnection(grab.GetOutputPort())
    png.Write()
    print(f"{out}: {path} (t = {t:g} s, {pts.GetNumberOfPoints()} particles, {nlayers} "
          f"layers), VTK {vtk.vtkVersion.GetVTKVersion()} offscreen, {w} x {h}, spheres of "
          f"the particles' radii coloured by layer, walls from walls.vtp; made by "
          f"{' '.join(argv)}")


if __name__ == "__main__":
    main(sys.argv)
