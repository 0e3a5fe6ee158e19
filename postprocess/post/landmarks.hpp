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

struct Landmarks {
  ValveFrame valve;
  std::string valve_source;
  Sphere upstream, downstream, bifurcation;
  std::string bifurcation_source;
  Vec3 slice_origin = Vec3::Zero();
  double slice_radius = 0;
};

// The landmarks of a run over its processed `steps` (the valve frame from the first step
// with a valve surface). InputError naming the parameter to give when the geometry does
// not place one.
Landmarks place_landmarks(const Parameters& p, const RunFolder& run, const std::vector<size_t>& steps,
                          const BoundaryFaces& faces, const BoundaryIntegrator& integrator);
void log_landmarks(const Landmarks& landmarks);

// The three spheres as one surface (POST/landmarks.vtp), point array LandmarkId 0, 1, 2.
vtkSmartPointer<vtkPolyData> landmark_spheres(const Landmarks& landmarks);

// A point parameter as a vector; InputError when it has not three components.
Vec3 point_parameter(const Parameters& p, const std::string& key);
std::string format_point(const Vec3& x);

}  // namespace pulmo::post
