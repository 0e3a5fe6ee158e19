// The picture beside landmarks.json: the artery semi-transparent, the centreline, the ring
// (the wall loop of the ring plane), the axis, the six stent vertices and the three
// commissures, seen along the axis (from downstream) and across it, side by side.
//
// VTK 9.1 on Debian renders through X only. The stage draws in a child process (this same
// executable, hidden mode `--render-png`), under `xvfb-run -a` when there is no DISPLAY, so
// that a missing or broken X server costs the image only (a warning), never the landmarks.
#pragma once
#include <string>

#include "preprocess/landmarks/landmarks.hpp"

class vtkPolyData;

namespace pulmo::landmarks {

// What the child draws, as one polydata (metres): lines with cell data "Kind" (0 centreline,
// 1 ring, 2 commissure plane loop, 3 axis) and vertices (4 stent vertices, 5 commissures,
// 6 ring centre), field data RingPoint, RingNormal, Reference, RingDiameter.
vtkSmartPointer<vtkPolyData> scene_of(const Result& r);

// Child side (argv: --render-png ARTERY METRES_PER_UNIT SCENE PNG WIDTH HEIGHT): reads the
// capped artery and the scene, writes the PNG. Returns the exit code (0: written).
int render_png_main(int argc, char** argv);

// Parent side: writes the scene to a hidden temporary file beside `png_temp`, runs the child
// (under xvfb-run -a without a DISPLAY), and returns "" when `png_temp` was written, else the
// reason it was not.
std::string render_png(const Result& r, const std::string& artery, double metres_per_unit,
                       const std::string& png_temp, int width, int height);

}  // namespace pulmo::landmarks
