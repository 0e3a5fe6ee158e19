// Off-screen images with VTK (thesis figures 4.18-4.24). Debian's VTK 9.1 renders only
// through X: without a DISPLAY, pulmo-post re-executes itself under `xvfb-run -a`
// (main.cpp), so these functions always have a (virtual) display.
#pragma once
#include <memory>
#include <string>

#include "postprocess/post/probes.hpp"

class vtkDataSet;
class vtkPolyData;
class vtkUnstructuredGrid;

namespace pulmo::post {

struct View {
  Vec3 focal = Vec3::Zero(), normal = Vec3::UnitZ(), up = Vec3::UnitY();
  double distance = 1;  // camera distance from the focal point [m]
};

class ImageRenderer {
 public:
  ImageRenderer(int width, int height);
  ~ImageRenderer();
  // `field` (point data, magnitude if a vector) on the plane (origin, normal) through the
  // grid, the wall drawn translucent; streamlines of `velocity` seeded on a disc
  // (seed_origin, seed_normal, seed_radius) when seeds > 0.
  void slice(vtkUnstructuredGrid* grid, vtkPolyData* wall, const Vec3& origin, const Vec3& normal,
             const std::string& field, const std::string& label, int seeds, const Vec3& seed_origin,
             const Vec3& seed_normal,
             double seed_radius, const View& view, const std::string& title, const std::string& png);
  // A point field on a surface (WSS on the wall).
  void surface(vtkPolyData* surface, const std::string& field, const std::string& label, const View& view,
               const std::string& title, const std::string& png);
  // Q isosurfaces coloured by `field`, with the wall translucent and the valve drawn.
  void isosurface(vtkPolyData* iso, vtkPolyData* wall, vtkPolyData* valve, const std::string& field,
                  const std::string& label, const View& view, const std::string& title, const std::string& png);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace pulmo::post
