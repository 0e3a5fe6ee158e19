// The generic valve a placement starts from: either pulmo-synth's template (one .vtp with
// LeafletId, Attachment, FreeEdge, OpenDisplacement and the stent in field data) or a
// user's own valve given as a closed and an open surface with the same connectivity.
#pragma once
#include <string>

#include <vtkSmartPointer.h>

#include "preprocess/valve-place/registration.hpp"

class vtkPolyData;

namespace pulmo::valve {

struct ValveTemplate {
  vtkSmartPointer<vtkPolyData> surface;  // closed leaflets, metres, the template's frame
  std::string file;                      // where it came from (for messages)
  std::string unit;                      // the length unit the file was read in
  Points stent_vertices;                 // metres
  Points stent_ring;                     // metres; the stent vertices when the file has none
  Circle3 stent_circle;                  // least-squares circle through the stent vertices
  Vec3 axis = Vec3::UnitZ();             // unit, downstream (cusp nadirs -> commissures)
  Points commissures;                    // one per pair of neighbouring leaflets, metres
  int leaflets = 0;
  bool has_open_displacement = false;
};

// Reads pulmo-synth's template. `cli_unit` overrides its LengthUnit. InputError naming the
// file for a missing array, a missing stent, or (with need_open) no OpenDisplacement.
ValveTemplate read_template(const std::string& path, const std::string& cli_unit, bool need_open);

struct UserValveOptions {
  // A boundary edge is on the attachment line when it runs around the valve axis (within
  // 60 degrees of the circumferential direction) at a distance from the axis of at least
  // this fraction of the largest; the other boundary edges are the free edge.
  double attachment_radius_fraction = 0.5;
};
// A user's valve as a template: LeafletId from the connected components, Attachment and
// FreeEdge from the boundary and its distance to the ring, OpenDisplacement = open - closed,
// the stent from the commissures and cusp nadirs unless the closed file carries
// StentVertices. InputError when the two surfaces differ in connectivity.
ValveTemplate template_from_surfaces(const std::string& closed_path, const std::string& open_path,
                                     const std::string& cli_unit, const UserValveOptions& options);

// Derived template geometry (also used by the tests): the downstream axis and the
// commissures of the leaflets, from LeafletId and Attachment.
void derive_template_frame(ValveTemplate& t);

}  // namespace pulmo::valve
