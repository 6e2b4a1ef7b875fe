"""A ParaView view of one debrismps run: the particle series of this directory as Point Gaussian
spheres coloured by speed, the walls translucent grey, gravity pointing down the screen, and
(for a flume) the camera upstream looking down the flume.

debrismps copies this file beside ``particles.pvd`` into every run directory.
    paraview --script=paraview_view.py    the ParaView window with this view (debrismps paraview DIR)
    pvpython paraview_view.py view.png    no window: save the view at the last time as a PNG
It runs inside ParaView's Python (``paraview.simple``), not debrismps's, and reads the case
from ``case.json`` beside it.
"""

import json
import math
import os
import sys

from paraview.simple import (ColorBy, GetActiveCamera, GetActiveViewOrCreate, GetAnimationScene,
                             GetColorTransferFunction, GetOpacityTransferFunction, PVDReader,
                             Render, SaveScreenshot, Show, Threshold)

# ParaView's GUI runs a --script without __file__; debrismps paraview starts it in the run
# directory, so the working directory is the fallback.
RUN_DIR = os.path.dirname(os.path.abspath(__file__)) if "__file__" in globals() else os.getcwd()
KIND_FLUID, KIND_WALLS = (0, 0), (1, 2)  # debrismps.kinds: fluid; no-slip and free-slip walls

with open(os.path.join(RUN_DIR, "case.json"), encoding="utf-8") as stream:
    case = json.load(stream)
radius = 0.5 * case["particles"]["d0"]
slope = math.radians(case["gravity"]["slope_deg"])
up = (-math.sin(slope), 0.0, math.cos(slope))  # against gravity, in the case's frame

reader = PVDReader(registrationName="particles", FileName=os.path.join(RUN_DIR, "particles.pvd"))
times = reader.TimestepValues  # a sequence, or one number for a series of one snapshot
times = list(times) if hasattr(times, "__len__") else [times]
view = GetActiveViewOrCreate("RenderView")
scene = GetAnimationScene()
scene.UpdateAnimationUsingDataTimeSteps()
scene.AnimationTime = times[-1]  # the last time: a flume starts empty


def particles_of_kind(name, kinds):
    subset = Threshold(registrationName=name, Input=reader)
    subset.Scalars = ["POINTS", "kind"]
    if hasattr(subset, "LowerThreshold"):  # ParaView 5.10 and later
        subset.LowerThreshold, subset.UpperThreshold = kinds
    else:
        subset.ThresholdRange = list(kinds)
    display = Show(subset, view)
    display.SetRepresentationType("Point Gaussian")
    display.GaussianRadius = radius
    display.ShaderPreset = "Sphere"
    return subset, display


fluid, fluid_display = particles_of_kind("fluid", KIND_FLUID)
ColorBy(fluid_display, ("POINTS", "speed"))
fluid.UpdatePipeline(times[-1])
# A series with no fluid yet (a flume's first snapshot) has no speed range to take.
speeds = fluid.PointData["speed"] if "speed" in fluid.PointData.keys() else None
top_speed = max(speeds.GetRange()[1], 1e-6) if speeds is not None else 1.0
speed_colours = GetColorTransferFunction("speed")
speed_colours.ApplyPreset("Turbo", True)  # the colours of debrismps's PNG figures
speed_colours.AutomaticRescaleRangeMode = "Never"  # one scale over the whole series
speed_colours.RescaleTransferFunction(0.0, top_speed)
GetOpacityTransferFunction("speed").RescaleTransferFunction(0.0, top_speed)
fluid_display.SetScalarBarVisibility(view, True)

walls_display = particles_of_kind("walls", KIND_WALLS)[1]
walls_display.ColorArrayName = ["POINTS", ""]  # one solid colour
walls_display.AmbientColor = walls_display.DiffuseColor = [0.6, 0.6, 0.6]
walls_display.Opacity = 0.15

Render(view)  # before the camera is placed: ParaView fits the camera on the first render
bounds = reader.GetDataInformation().GetBounds()
centre = [(bounds[2 * i] + bounds[2 * i + 1]) / 2 for i in range(3)]
if case["geometry"]["type"] == "flume":
    # From above the inflow, looking down the flume; nearer than the whole flume's fit, which
    # leaves a long thin flume small in the middle of the window.
    looking, zoom = (1.0, 0.12, -0.5), 1.4
else:
    looking, zoom = (0.2, 1.0, -0.25), 1.0  # from the side, across the slab
view.CameraFocalPoint = centre
view.CameraPosition = [c - d for c, d in zip(centre, looking)]
view.CameraViewUp = list(up)
view.OrientationAxesVisibility = 1
view.ResetCamera()
GetActiveCamera().Dolly(zoom)
Render(view)

screenshots = [a for a in sys.argv[1:] if a.lower().endswith(".png")]
for path in screenshots:
    SaveScreenshot(path, view, ImageResolution=[1600, 900])
