"""A 3D view of a pump run's particles coloured by pressure, rendered by ParaView from the run's
XDMF output (the file a user opens in ParaView): the water as points coloured by pressure, the
impeller's wall particles grey, the casing's cut away on the viewer's side.

usage: xvfb-run -a pvpython scripts/render_pump_3d.py RUN_DIR TIME OUT.png [--pmax PA]
  (ParaView from Debian's `paraview` and `python3-paraview`; not needed by `make run` or the tests)
"""
import sys

from paraview.simple import (  # noqa: F401 (pvpython's module)
    ColorBy, CreateView, GetColorTransferFunction, GetScalarBar, Render, SaveScreenshot, Show, Threshold, Clip, Text,
    XDMFReader, UpdatePipeline, GetActiveViewOrCreate)


def main():
    if len(sys.argv) < 4:
        sys.exit(__doc__)
    run_dir, time, out = sys.argv[1], float(sys.argv[2]), sys.argv[3]
    pmax = float(sys.argv[sys.argv.index("--pmax") + 1]) if "--pmax" in sys.argv else None
    reader = XDMFReader(FileNames=[run_dir + "/particles.xdmf"])
    reader.PointArrayStatus = ["pressure", "kind", "body", "velocity"]
    times = list(reader.TimestepValues) if reader.TimestepValues else [0.0]
    t = min(times, key=lambda v: abs(v - time))
    UpdatePipeline(time=t, proxy=reader)

    view = CreateView("RenderView")
    view.ViewSize = [1400, 1000]
    view.ViewTime = t
    try:  # ParaView 5.10+: the background comes from the colour palette unless told otherwise
        view.UseColorPaletteForBackground = 0
    except AttributeError:
        pass
    view.Background = [1.0, 1.0, 1.0]
    view.OrientationAxesVisibility = 1

    # The water: kind 0.
    water = Threshold(Input=reader)
    water.Scalars = ["POINTS", "kind"]
    water.LowerThreshold, water.UpperThreshold = 0, 0
    water_display = Show(water, view)
    water_display.SetRepresentationType("Point Gaussian")
    water_display.GaussianRadius = 0.0006
    ColorBy(water_display, ("POINTS", "pressure"))
    lut = GetColorTransferFunction("pressure")
    lut.ApplyPreset("Jet", True)
    if pmax:
        lut.RescaleTransferFunction(0.0, pmax)
    else:
        water_display.RescaleTransferFunctionToDataRange(False, True)
    bar = GetScalarBar(lut, view)
    bar.Title = "pressure [Pa]"
    bar.ComponentTitle = ""
    bar.TitleColor = [0, 0, 0]
    bar.LabelColor = [0, 0, 0]
    water_display.SetScalarBarVisibility(view, True)

    # The impeller: wall particles of body 0.
    impeller = Threshold(Input=reader)
    impeller.Scalars = ["POINTS", "body"]
    impeller.LowerThreshold, impeller.UpperThreshold = 0, 1000
    inner = Threshold(Input=impeller)
    inner.Scalars = ["POINTS", "kind"]
    inner.LowerThreshold, inner.UpperThreshold = 1, 1
    impeller_display = Show(inner, view)
    impeller_display.SetRepresentationType("Point Gaussian")
    impeller_display.GaussianRadius = 0.0006
    ColorBy(impeller_display, None)
    impeller_display.AmbientColor = impeller_display.DiffuseColor = [0.35, 0.35, 0.35]

    # The casing (wall particles of no body) without its end plate on the viewer's side.
    casing = Threshold(Input=reader)
    casing.Scalars = ["POINTS", "body"]
    casing.LowerThreshold, casing.UpperThreshold = -1, -1
    casing_wall = Threshold(Input=casing)
    casing_wall.Scalars = ["POINTS", "kind"]
    casing_wall.LowerThreshold, casing_wall.UpperThreshold = 1, 1
    cut = Clip(Input=casing_wall)
    cut.ClipType = "Plane"
    cut.ClipType.Origin = [0.0, 0.0, 0.0]
    cut.ClipType.Normal = [0.0, 0.0, 1.0]
    cut.Invert = 1  # keep z < 0: the far end plate and half of the cylinder
    casing_display = Show(cut, view)
    casing_display.SetRepresentationType("Points")
    casing_display.PointSize = 1
    ColorBy(casing_display, None)
    casing_display.AmbientColor = casing_display.DiffuseColor = [0.75, 0.75, 0.8]
    casing_display.Opacity = 0.35

    label = Text(Text=f"t = {t * 1e3:.0f} ms   ({run_dir.rstrip('/').split('/')[-1]})")
    label_display = Show(label, view)
    label_display.Color = [0, 0, 0]
    label_display.WindowLocation = "Upper Left Corner"
    label_display.FontSize = 14
    view.OrientationAxesLabelColor = [0, 0, 0]

    view.ResetCamera()
    camera = view.GetActiveCamera()
    camera.SetFocalPoint(0.0, 0.0, 0.0)
    camera.SetPosition(0.10, 0.07, 0.26)  # in front of the near end, above and to the side
    camera.SetViewUp(0.0, 1.0, 0.0)       # gravity (-y) points down the picture
    view.ResetCamera()
    camera.Dolly(1.25)
    Render(view)
    SaveScreenshot(out, view, ImageResolution=[1000, 720])
    print(f"{out}: t = {t:g} s (asked {time:g} s)")


if __name__ == "__main__":
    main()
