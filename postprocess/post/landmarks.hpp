// Where pulmo-post takes its point quantities (thesis 4.3-4.4 read them by hand in
// ParaView): the valve frame, the two control-volume spheres either side of the valve, the
// velocity slice upstream of it, and the bifurcation sphere. Each comes from parameters
// when given, else from the run's own geometry (the valve surface, the boundary tags).
#pragma once
#include <string>
#include <vector>

#include <vtkSmartPointer.h>

#include "postprocess/post/probes.hpp"

class vtkPolyData;

namespace pulmo {
class Parameters;
}

namespace pulmo::post {

class BoundaryIntegrator;
class RunFolder;
struct BoundaryFaces;

// Where each quantity is taken. A run without a valve (no valve-NNNNNN.vtp, no valve/
// parameters) has no control volumes; its frame is the inlet's (centre one inlet radius
// inside, axis into the domain), which places the velocity slice and the images. A mesh
// with fewer than two outlets has no bifurcation sphere. Neither is an error.
struct Landmarks {
  ValveFrame valve;  // the valve's frame, or the inlet's when has_valve is false
  bool has_valve = false;
  std::string valve_source;
  Sphere upstream, downstream, bifurcation;  // where they were asked for (fitted by the probes)
  bool has_bifurcation = false;
  std::string bifurcation_source;
  Vec3 slice_origin = Vec3::Zero();
  double slice_radius = 0;
};

// The landmarks of a run over its processed `steps` (the valve frame from the first step
// with a valve surface). InputError only for inconsistent parameters.
Landmarks place_landmarks(const Parameters& p, const RunFolder& run, const std::vector<size_t>& steps,
                          const BoundaryFaces& faces, const BoundaryIntegrator& integrator);
void log_landmarks(const Landmarks& landmarks);

// The spheres that were placed as one surface (POST/landmarks.vtp), point array LandmarkId
// 0 upstream, 1 downstream, 2 bifurcation.
vtkSmartPointer<vtkPolyData> landmark_spheres(const std::vector<std::pair<int, Sphere>>& spheres);

// A point parameter as a vector; InputError when it has not three components.
Vec3 point_parameter(const Parameters& p, const std::string& key);
std::string format_point(const Vec3& x);

}  // namespace pulmo::post
