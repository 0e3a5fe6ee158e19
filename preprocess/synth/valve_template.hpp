// The generic trileaflet valve template of pulmo-synth (the stand-in for the Zygote
// model of thesis 3.2.1): three closed leaflets as one triangulated surface in the
// template's OWN frame and unit, with the opening field and the stent.
//
// Template frame (millimetres, field data LengthUnit = "mm"):
//   z axis   = valve axis, pointing downstream (right ventricle -> pulmonary artery);
//   origin   = centre of the annulus, the plane z = 0 through the three leaflet nadirs;
//   leaflets attach on the cylinder of radius R (annulus_radius) along a scalloped line
//            z = H_c (1 - sin(pi u)), u in [0, 1] from one commissure to the next;
//   commissure k (k = 0, 1, 2) at azimuth commissure_angle + 120 k (counter-clockwise
//            seen from downstream, i.e. about +z), height H_c, on that cylinder;
//   leaflet k spans the sector from commissure k to commissure k+1;
//   stent    = a hexagon in the plane z = H_s (stent_height) whose six vertices lie on
//            the circle of radius R_s (stent_radius); vertex 2k at the azimuth of
//            commissure k, vertex 2k+1 at the azimuth of the middle of leaflet k.
#pragma once
#include <string>

#include <Eigen/Dense>
#include <vtkSmartPointer.h>

class vtkPolyData;

namespace pulmo::synth {

struct ValveTemplateShape {
  double annulus_radius = 10;          // R [mm]
  double commissure_height = 12.5;     // H_c [mm]
  double stent_height = 15;            // H_s [mm], the ring plane
  double stent_radius = 11.25;         // R_s [mm]
  double coaptation_gap = 0.2;         // distance between neighbouring closed free edges [mm]
  double free_edge_sag = 0.15;         // the centre of the closed free edges lies H_c (1 - sag) high
  double belly_depth = 0.2;            // closed leaflets bulge upstream by belly_depth H_c
  double open_radius = 8.6;            // radius of the middle of the open free edges [mm]
  double commissure_angle_deg = 90;    // azimuth of commissure 0 from +x
  long circumferential_cells = 48;     // per leaflet, commissure to commissure
  long radial_cells = 16;              // attachment to free edge
  long stent_ring_points = 72;
};

void validate(const ValveTemplateShape& shape);  // InputError with one sentence

// Closed leaflets with point data LeafletId, Attachment, FreeEdge, OpenDisplacement,
// Normals, and field data StentVertices, StentRing, Commissures, AnnulusRadius,
// LengthUnit.
vtkSmartPointer<vtkPolyData> build_valve_template(const ValveTemplateShape& shape);

// Measurements (also used by the tests), in the surface's unit.
// Largest distance from a free-edge point to the nearest free edge of another leaflet.
double coaptation_gap(vtkPolyData* valve);
// Unobstructed area of the open valve (closed + OpenDisplacement) seen along `axis`
// through a circle of radius R about `centre`, divided by pi R^2.
double open_orifice_fraction(vtkPolyData* valve, const Eigen::Vector3d& centre,
                             const Eigen::Vector3d& axis, double annulus_radius);

}  // namespace pulmo::synth
