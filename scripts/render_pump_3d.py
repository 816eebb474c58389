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


def select(source, array, low, high):
    """The particles of source whose point array lies in [low, high] (kind, body)."""
    t = Threshold(Input=source)
    t.Scalars = ["POINTS", array]
    t.LowerThreshold, t.UpperThreshold = low, high
    return t


def show_particles(source, view, radius, color=None):
    """source as spheres of the given radius; grey (color) or left to be coloured by an array."""
    display = Show(source, view)
    display.SetRepresentationType("Point Gaussian")
    display.GaussianRadius = radius
    if color is not None:
        ColorBy(display, None)
        display.AmbientColor = display.DiffuseColor = color
    return display


def spacing_of(run_dir):
    """l0 from particles.h5 (root attribute), for the particles' drawn radius; 1.5 mm without h5py."""
    try:
        import h5py
        with h5py.File(run_dir + "/particles.h5", "r") as f:
            return float(f.attrs["spacing"])
    except Exception:  # noqa: BLE001 (pvpython may lack h5py: the default pump's spacing)
        return 0.0015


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

    radius = 0.4 * spacing_of(run_dir)

    # The water: kind 0, coloured by pressure.
    water_display = show_particles(select(reader, "kind", 0, 0), view, radius)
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

    # The impeller: the wall particles (kind 1) of the bodies.
    show_particles(select(select(reader, "body", 0, 1000), "kind", 1, 1), view, radius, [0.35, 0.35, 0.35])

    # The casing (wall particles of no body) without its end plate on the viewer's side.
    cut = Clip(Input=select(select(reader, "body", -1, -1), "kind", 1, 1))
    cut.ClipType = "Plane"
    cut.ClipType.Origin = [0.0, 0.0, 0.0]
    cut.ClipType.Normal = [0.0, 0.0, 1.0]
    cut.Invert = 1  # keep z < 0: the far end plate and half of the cylinder
    casing_display = show_particles(cut, view, 0.5 * radius, [0.75, 0.75, 0.8])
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
