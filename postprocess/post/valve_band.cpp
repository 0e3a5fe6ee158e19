#include "postprocess/post/valve_band.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include <fmt/format.h>
#include <vtkCell.h>
#include <vtkDataArray.h>
#include <vtkGenericCell.h>
#include <vtkIdList.h>
#include <vtkPointData.h>
#include <vtkPolyData.h>
#include <vtkStaticCellLocator.h>
#include <vtkUnstructuredGrid.h>

#include "pipeline/errors.hpp"
#include "pipeline/log.hpp"
#include "pipeline/vtk_io.hpp"

namespace pulmo::post {
namespace {

// Two unit vectors completing the unit `axis` to an orthonormal frame.
std::pair<Vec3, Vec3> cross_section_basis(const Vec3& axis) {
  const Vec3 t = std::abs(axis[0]) < 0.9 ? Vec3::UnitX() : Vec3::UnitY();
  const Vec3 e1 = t.cross(axis).normalized();
  return {e1, axis.cross(e1)};
}

// Largest distance between two vertices of a cell (the h of the mesh reports).
double cell_diameter(vtkUnstructuredGrid* mesh, long long cell) {
  vtkIdList* ids = mesh->GetCell(cell)->GetPointIds();
  double best = 0;
  for (vtkIdType a = 0; a < ids->GetNumberOfIds(); ++a)
    for (vtkIdType b = a + 1; b < ids->GetNumberOfIds(); ++b) {
      double x[3], y[3];
      mesh->GetPoint(ids->GetId(a), x);
      mesh->GetPoint(ids->GetId(b), y);
      best = std::max(best, std::sqrt(std::pow(x[0] - y[0], 2) + std::pow(x[1] - y[1], 2) + std::pow(x[2] - y[2], 2)));
    }
  return best;
}

// Share of the segment from phi = a to phi = b where |phi| <= band. phi is continuous and
// 1-Lipschitz along a line except across the extension of a free edge, where it jumps:
// there (|b - a| well beyond the segment length) the segment counts by its end points.
double share_in_band(double a, double b, double band, double length) {
  const bool in_a = std::abs(a) <= band, in_b = std::abs(b) <= band;
  if (std::abs(b - a) > 1.5 * length) return 0.5 * (in_a + in_b);
  if (a == b) return in_a ? 1.0 : 0.0;
  // phi(s) = a + (b - a) s on [0, 1]: the interval where -band <= phi <= band.
  double s0 = (-band - a) / (b - a), s1 = (band - a) / (b - a);
  if (s0 > s1) std::swap(s0, s1);
  return std::max(0.0, std::min(1.0, s1) - std::max(0.0, s0));
}

}  // namespace

ValveBandProbe::ValveBandProbe(vtkUnstructuredGrid* mesh, vtkStaticCellLocator* locator, const ValveFrame& valve,
                               const ValveBandSettings& s, const StepValves& first_valve, const std::string& what)
    : settings_(s) {
  require_input(s.half_thickness > 0, fmt::format("{}: the valve half thickness must be positive", what));
  require_input(s.half_length > 0, fmt::format("{}: the line half length must be positive", what));
  require_input(!s.radii.empty() && s.azimuths >= 1, fmt::format("{}: no lines (radii or azimuths empty)", what));
  for (double r : s.radii)
    require_input(r >= 0 && r < 1, fmt::format("{}: line radius {} is not a fraction of the valve radius in [0, 1)", what, r));
  const auto [e1, e2] = cross_section_basis(valve.normal);
  auto cell = vtkSmartPointer<vtkGenericCell>::New();
  const int n = s.samples_per_half;
  const double ds = s.half_length / n;
  for (double rf : s.radii) {
    const int count = rf == 0 ? 1 : s.azimuths;
    for (int k = 0; k < count; ++k) {
      const double th = 2 * M_PI * k / count, r = rf * valve.radius;
      Vec3 o;
      for (int d = 0; d < 3; ++d) o[d] = valve.centre[d] + r * (std::cos(th) * e1[d] + std::sin(th) * e2[d]);
      std::vector<Sample> all(2 * n + 1);
      std::vector<char> inside(all.size(), 0);
      for (int j = -n; j <= n; ++j) {
        Sample& p = all[j + n];
        for (int d = 0; d < 3; ++d) p.x[d] = o[d] + j * ds * valve.normal[d];
        double pc[3], w[8];
        const vtkIdType id = locator->FindCell(p.x.data(), 0, cell, pc, w);
        if (id < 0) continue;
        vtkIdList* ids = mesh->GetCell(id)->GetPointIds();
        if (ids->GetNumberOfIds() != 8) continue;
        for (int a = 0; a < 8; ++a) p.ids[a] = ids->GetId(a), p.w[a] = w[a];
        p.cell = id;
        inside[j + n] = 1;
      }
      if (!inside[n]) continue;  // the line's valve point is outside the domain
      int lo = n, hi = n;        // the stretch inside the mesh around the valve point
      while (lo > 0 && inside[lo - 1]) --lo;
      while (hi < 2 * n && inside[hi + 1]) ++hi;
      lines_.emplace_back(all.begin() + lo, all.begin() + hi + 1);
    }
  }
  require_input(!lines_.empty(), fmt::format("{}: no line through the valve disc lies inside the fluid domain", what));
  if (s.cell_size > 0) {
    h_ = s.cell_size;
    return;
  }
  // Automatic h: the mesh size where the leaflets are, i.e. of the cells around the layer.
  std::vector<long long> cells;
  for (const Line& line : lines_) {
    const auto phi = phi_of(line, first_valve);
    for (size_t j = 0; j < line.size(); ++j)
      if (std::abs(phi[j]) <= s.half_thickness) cells.push_back(line[j].cell);
  }
  if (cells.empty()) {
    log::warning("{}: no line point lies within eps of the valve; h from every cell the lines cross", what);
    for (const Line& line : lines_)
      for (const Sample& p : line) cells.push_back(p.cell);
  }
  std::sort(cells.begin(), cells.end());
  cells.erase(std::unique(cells.begin(), cells.end()), cells.end());
  for (long long c : cells) h_ += cell_diameter(mesh, c) / static_cast<double>(cells.size());
}

StepValves::StepValves(const std::vector<std::string>& files) {
  valve_geometry::ValveLevelSetOptions shape_only;
  shape_only.curvature = false;  // the distance needs no curvature fit
  for (const auto& f : files) {
    const auto surface = valve_geometry::valve_surface_from_polydata(read_surface(f), f, false,
                                                                    valve_geometry::ValveArrays::shape);
    surfaces_.emplace_back(surface, shape_only);
  }
}

double StepValves::phi(const Vec3& x) const {
  const Eigen::Vector3d p(x[0], x[1], x[2]);
  double phi = std::numeric_limits<double>::quiet_NaN();
  for (const auto& s : surfaces_) phi = valve_geometry::nearer_phi(phi, s.evaluate(p, 0.0).phi);
  return phi;
}

std::vector<double> ValveBandProbe::phi_of(const Line& line, const StepValves& valves) {
  require_input(!valves.empty(), "valve band: the step has no valve surface");
  std::vector<double> phi(line.size());
  for (size_t j = 0; j < line.size(); ++j) phi[j] = valves.phi(line[j].x);
  return phi;
}

ValveBandResult ValveBandProbe::evaluate(const std::vector<double>& pressure, const StepValves& valves) const {
  ValveBandResult out;
  const double band = this->band(), ds = settings_.half_length / settings_.samples_per_half;
  double sum_total = 0, sum_band = 0;
  out.fraction_min = std::numeric_limits<double>::infinity();
  out.fraction_max = -std::numeric_limits<double>::infinity();
  for (const Line& line : lines_) {
    const auto phi = phi_of(line, valves);
    // Only a line that starts upstream and ends downstream of the leaflets, both ends
    // outside the band, measures the whole drop across it.
    if (!(phi.front() < -band && phi.back() > band)) continue;
    std::vector<double> p(line.size(), 0.0);
    for (size_t j = 0; j < line.size(); ++j)
      for (int a = 0; a < 8; ++a) p[j] += line[j].w[a] * pressure[line[j].ids[a]];
    double in_band = 0;
    for (size_t j = 0; j + 1 < line.size(); ++j) in_band += share_in_band(phi[j], phi[j + 1], band, ds) * (p[j] - p[j + 1]);
    const double total = p.front() - p.back();
    sum_total += total;
    sum_band += in_band;
    ++out.lines;
    if (total != 0) {
      out.fraction_min = std::min(out.fraction_min, in_band / total);
      out.fraction_max = std::max(out.fraction_max, in_band / total);
    }
  }
  const double nan = std::numeric_limits<double>::quiet_NaN();
  if (out.lines == 0) return {nan, nan, nan, nan, nan, 0};
  out.dp_total = sum_total / out.lines;
  out.dp_band = sum_band / out.lines;
  out.fraction = sum_total != 0 ? sum_band / sum_total : nan;
  if (!std::isfinite(out.fraction_min)) out.fraction_min = out.fraction_max = nan;
  return out;
}

}  // namespace pulmo::post
