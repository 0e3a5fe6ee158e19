// Where the pressure drops across the valve (Scenario Trial check "valve closed,
// at least 90 % of the pressure drop lies within |phi| <= eps + h of the leaflets"): the
// resistive layer of the RIIS method should carry the whole jump of a closed valve, and
// the smearing of a mesh of size h widens it by about h.
//
// Measured along lines parallel to the valve axis through the valve disc (a polar grid of
// lines at given fractions of the valve radius): each line runs from `half_length`
// upstream to `half_length` downstream of the valve centre (cut at the mesh boundary),
// its total drop is p(start) - p(end), its band drop the part of that accumulated on the
// stretch where |phi| <= eps + h. phi is the solver's own signed distance to the step's
// valve surfaces (pipeline/valve: the sign from the oriented normal at the closest point,
// with the free-edge rule, so that it jumps across the extension of a leaflet past its
// free edge; with several surfaces the nearest one's), so the band measured here is the
// band pulmo-fsi applied. p and phi are sampled on points `half_length / 100` apart, and a
// segment is split where the linear interpolant of phi crosses +-(eps + h): a pressure
// linear along the line gives the exact band share.
#pragma once
#include <string>
#include <vector>

#include "pipeline/valve/valve_geometry.hpp"
#include "postprocess/post/probes.hpp"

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

// One output step's valve surfaces (RUN/valve-NNNNNN*.vtp) as the solver's level sets.
class StepValves {
 public:
  explicit StepValves(const std::vector<std::string>& files);
  // The signed distance of the nearest surface [m] (pulmo-fsi's node phi at this point).
  double phi(const Vec3& x) const;
  bool empty() const { return surfaces_.empty(); }

 private:
  std::vector<valve_geometry::ValveLevelSet> surfaces_;
};

class ValveBandProbe {
 public:
  // `first_valve` (a processed step's valve surfaces, normally the closed ones) sets the
  // automatic cell size: the mean diameter (largest vertex distance) of the mesh cells
  // that hold a sample point within |phi| <= eps of it.
  ValveBandProbe(vtkUnstructuredGrid* mesh, vtkStaticCellLocator* locator, const ValveFrame& valve,
                 const ValveBandSettings& settings, const StepValves& first_valve, const std::string& what);
  // The drop of `pressure` (one value per mesh point) across the band of `valves`.
  ValveBandResult evaluate(const std::vector<double>& pressure, const StepValves& valves) const;
  double cell_size() const { return h_; }
  double band() const { return settings_.half_thickness + h_; }
  double half_length() const { return settings_.half_length; }
  size_t line_count() const { return lines_.size(); }

 private:
  struct Sample {
    Vec3 x = Vec3::Zero();
    std::array<long long, 8> ids{};
    std::array<double, 8> w{};
    long long cell = -1;
  };
  using Line = std::vector<Sample>;  // upstream to downstream
  static std::vector<double> phi_of(const Line& line, const StepValves& valves);
  ValveBandSettings settings_;
  std::vector<Line> lines_;
  double h_ = 0;
};

}  // namespace pulmo::post
