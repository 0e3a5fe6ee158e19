// Where the pressure drops across the valve (issue 7, Scenario Trial check "valve closed,
// at least 90 % of the pressure drop lies within |phi| <= eps + h of the leaflets"): the
// resistive layer of the RIIS method should carry the whole jump of a closed valve, and
// the smearing of a mesh of size h widens it by about h.
//
// Measured along lines parallel to the valve axis through the valve disc (a polar grid of
// lines at given fractions of the valve radius): each line runs from `half_length`
// upstream to `half_length` downstream of the valve centre (cut at the mesh boundary),
// its total drop is p(start) - p(end), its band drop the part of that accumulated on the
// stretch where |phi| <= eps + h. phi is the signed distance to the step's valve surface
// (model-notes 3: sign from the oriented normal at the closest point, so that it jumps
// across the extension of a leaflet past its free edge), p and phi are sampled on points
// `half_length / 100` apart, and a segment is split where the linear interpolant of phi
// crosses +-(eps + h): a pressure linear along the line gives the exact band share.
#pragma once
#include <string>
#include <vector>

#include "postprocess/post/probes.hpp"

class vtkPolyData;
class vtkStaticCellLocator;
class vtkUnstructuredGrid;

namespace pulmo::post {

struct ValveBandSettings {
  double half_thickness = 2.5e-3;  // eps of the run [m]
  double cell_size = 0;            // h [m]; 0: from the mesh (see ValveBandProbe)
  double half_length = 0;          // [m] line extent either side of the valve centre
  std::vector<double> radii{0.2, 0.45, 0.7};  // line positions, fractions of the valve radius
  int azimuths = 8;                           // lines per radius
  int samples_per_half = 100;                 // sample points per half line
};

struct ValveBandResult {
  double dp_total = 0;  // mean over the lines of p(start) - p(end) [Pa]
  double dp_band = 0;   // mean over the lines of the drop within |phi| <= eps + h [Pa]
  double fraction = 0;  // dp_band / dp_total (NaN when dp_total is 0)
  double fraction_min = 0, fraction_max = 0;  // over the lines
  int lines = 0;        // lines that cross the valve and leave the band at both ends
};

class ValveBandProbe {
 public:
  // `first_valve` (a processed step's valve surface, normally the closed one) sets the
  // automatic cell size: the mean diameter (largest vertex distance) of the mesh cells
  // that hold a sample point within |phi| <= eps of it.
  ValveBandProbe(vtkUnstructuredGrid* mesh, vtkStaticCellLocator* locator, const ValveFrame& valve,
                 const ValveBandSettings& settings, vtkPolyData* first_valve, const std::string& what);
  // The drop of `pressure` (one value per mesh point) across the band of `valve`.
  ValveBandResult evaluate(const std::vector<double>& pressure, vtkPolyData* valve) const;
  double cell_size() const { return h_; }
  double band() const { return settings_.half_thickness + h_; }
  double half_length() const { return settings_.half_length; }
  size_t line_count() const { return lines_.size(); }

 private:
  struct Sample {
    Vec3 x{};
    std::array<long long, 8> ids{};
    std::array<double, 8> w{};
    long long cell = -1;
  };
  using Line = std::vector<Sample>;  // upstream to downstream
  std::vector<double> phi_of(const Line& line, vtkPolyData* valve) const;
  ValveBandSettings settings_;
  std::vector<Line> lines_;
  double h_ = 0;
};

}  // namespace pulmo::post
