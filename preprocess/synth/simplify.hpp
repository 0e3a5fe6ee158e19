// Edge-collapse simplification of an open triangulated surface (CGAL): the link
// condition keeps it manifold, collapses on the boundary keep its vertices in their
// loop's plane (the open ends stay planar), and a collapse that would turn a triangle
// over is refused.
#pragma once
#include <vector>

#include <vtkSmartPointer.h>

class vtkPolyData;

namespace pulmo::synth {

// Keeps about `keep_ratio` (0..1] of the edges. The input must be an oriented manifold.
vtkSmartPointer<vtkPolyData> simplify_surface(vtkPolyData* surface, double keep_ratio);
// The same, and no collapse leaves an edge longer than the smaller `max_edge_length` of the
// edge's two end points (one value per input point; a merged vertex keeps the smaller one):
// thin vessels keep enough edges around their circumference.
vtkSmartPointer<vtkPolyData> simplify_surface(vtkPolyData* surface, double keep_ratio,
                                              const std::vector<double>& max_edge_length);

}  // namespace pulmo::synth
