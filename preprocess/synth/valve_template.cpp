#include "preprocess/synth/valve_template.hpp"

#include <algorithm>
#include <cmath>
#include <vector>

#include <fmt/format.h>
#include <vtkCellArray.h>
#include <vtkDoubleArray.h>
#include <vtkFieldData.h>
#include <vtkIdList.h>
#include <vtkIntArray.h>
#include <vtkPointData.h>
#include <vtkPoints.h>
#include <vtkPolyData.h>

#include "pipeline/errors.hpp"
#include "pipeline/schemas.hpp"
#include "pipeline/units.hpp"
#include "preprocess/synth/mesh_checks.hpp"

namespace pulmo::synth {

namespace {

using Vec3 = Eigen::Vector3d;
using Vec2 = Eigen::Vector2d;
constexpr double pi = 3.14159265358979323846;
double rad(double deg) { return deg * pi / 180.0; }
Vec2 azimuth(double a) { return {std::cos(a), std::sin(a)}; }

void require(bool ok, const std::string& message) {
  if (!ok) throw InputError(message);
}

// One leaflet, parametrised by u (commissure k -> commissure k+1) and v (attachment ->
// free edge).
class Leaflet {
 public:
  Leaflet(const ValveTemplateShape& s, int k) : s_(s) {
    const double theta0 = rad(s.commissure_angle_deg + 120.0 * k), theta1 = theta0 + rad(120);
    const double g = 0.5 * s.coaptation_gap, R = s.annulus_radius;
    // The free edge runs on two lines parallel to the sector's sides, g inside: they
    // meet on the bisector and reach the wall a little off the commissure azimuths.
    centre_ = azimuth(theta0 + rad(60)) * (g / std::sin(rad(60)));
    wall0_ = g * azimuth(theta0 + rad(90)) + std::sqrt(R * R - g * g) * azimuth(theta0);
    wall1_ = g * azimuth(theta1 - rad(90)) + std::sqrt(R * R - g * g) * azimuth(theta1);
    angle0_ = std::atan2(wall0_.y(), wall0_.x());
    angle1_ = std::atan2(wall1_.y(), wall1_.x());
    while (angle1_ < angle0_) angle1_ += 2 * pi;
  }

  double attachment_z(double u) const { return s_.commissure_height * (1 - std::sin(pi * u)); }
  double angle(double u) const { return angle0_ + u * (angle1_ - angle0_); }

  Vec3 closed(double u, double v) const {
    const Vec2 a = s_.annulus_radius * azimuth(angle(u));
    const Vec2 f = u <= 0.5 ? wall0_ + (centre_ - wall0_) * (2 * u) : centre_ + (wall1_ - centre_) * (2 * u - 1);
    const double z_free = s_.commissure_height * (1 - s_.free_edge_sag * (1 - std::abs(1 - 2 * u)));
    const Vec2 xy = (1 - v) * a + v * f;
    const double z = (1 - v) * attachment_z(u) + v * z_free -
                     s_.belly_depth * s_.commissure_height * std::sin(pi * v) * std::sin(pi * u);
    return {xy.x(), xy.y(), z};
  }

  // Open: the leaflet swings up against the wall, keeping roughly its length; its free
  // edge comes in to open_radius mid-leaflet and back to the wall at the commissures.
  Vec3 open(double u, double v, double length) const {
    const double R = s_.annulus_radius;
    const double rho = R - (R - s_.open_radius) * std::sqrt(std::sin(pi * u)) * std::pow(v, 0.8);
    const Vec2 xy = rho * azimuth(angle(u));
    return {xy.x(), xy.y(), attachment_z(u) + 0.95 * v * length};
  }

  double closed_length(double u, int steps) const {
    double len = 0;
    for (int j = 0; j < steps; ++j) len += (closed(u, (j + 1.0) / steps) - closed(u, double(j) / steps)).norm();
    return len;
  }

 private:
  const ValveTemplateShape& s_;
  Vec2 centre_, wall0_, wall1_;
  double angle0_ = 0, angle1_ = 0;
};

vtkSmartPointer<vtkDoubleArray> named_array(const char* name, int components) {
  auto a = vtkSmartPointer<vtkDoubleArray>::New();
  a->SetName(name);
  a->SetNumberOfComponents(components);
  return a;
}

vtkSmartPointer<vtkIntArray> named_int_array(const char* name) {
  auto a = vtkSmartPointer<vtkIntArray>::New();
  a->SetName(name);
  return a;
}

Vec3 point_of(vtkPolyData* s, vtkIdType i) {
  double p[3];
  s->GetPoint(i, p);
  return {p[0], p[1], p[2]};
}

double point_segment_distance(const Vec3& p, const Vec3& a, const Vec3& b) {
  const Vec3 ab = b - a;
  const double t = ab.squaredNorm() > 0 ? std::clamp((p - a).dot(ab) / ab.squaredNorm(), 0.0, 1.0) : 0.0;
  return (a + t * ab - p).norm();
}

}  // namespace

void validate(const ValveTemplateShape& s) {
  require(s.annulus_radius > 0, fmt::format("valve/annulus_radius = {} mm must be positive", s.annulus_radius));
  require(s.commissure_height > 0 && s.commissure_height < s.stent_height,
          fmt::format("valve/commissure_height = {} mm must be positive and below valve/stent_height = {} mm",
                      s.commissure_height, s.stent_height));
  require(s.stent_radius >= s.annulus_radius,
          "valve/stent_radius must not be smaller than valve/annulus_radius (the stent holds the leaflets)");
  require(s.coaptation_gap >= 0 && s.coaptation_gap < 0.1 * s.annulus_radius,
          fmt::format("valve/coaptation_gap = {} mm must lie in [0, {}) mm (a tenth of the annulus radius)",
                      s.coaptation_gap, 0.1 * s.annulus_radius));
  require(s.open_radius > 0.5 * s.annulus_radius && s.open_radius < s.annulus_radius,
          "valve/open_radius must lie between half the annulus radius and the annulus radius");
  require(s.free_edge_sag >= 0 && s.free_edge_sag < 0.5, "valve/free_edge_sag must lie in [0, 0.5)");
  require(s.belly_depth >= 0 && s.belly_depth < 0.35, "valve/belly_depth must lie in [0, 0.35)");
}

vtkSmartPointer<vtkPolyData> build_valve_template(const ValveTemplateShape& s) {
  validate(s);
  const int nu = static_cast<int>(s.circumferential_cells), nv = static_cast<int>(s.radial_cells);
  auto points = vtkSmartPointer<vtkPoints>::New();
  points->SetDataTypeToDouble();
  auto polys = vtkSmartPointer<vtkCellArray>::New();
  auto leaflet_id = named_int_array(schema::leaflet_id);
  auto attachment = named_int_array(schema::attachment);
  auto free_edge = named_int_array(schema::free_edge);
  auto open = named_array(schema::open_displacement, 3);

  for (int k = 0; k < 3; ++k) {
    const Leaflet leaflet(s, k);
    auto add = [&](double u, double v, bool on_attachment, bool on_free_edge, double length) {
      const Vec3 c = leaflet.closed(u, v), o = leaflet.open(u, v, length);
      const vtkIdType id = points->InsertNextPoint(c.data());
      leaflet_id->InsertNextValue(k);
      attachment->InsertNextValue(on_attachment);
      free_edge->InsertNextValue(on_free_edge);
      const Vec3 g = o - c;
      open->InsertNextTuple(g.data());
      return id;
    };
    // The commissures are single points where attachment line and free edge meet.
    const vtkIdType first = add(0, 0, true, true, 0), last = add(1, 0, true, true, 0);
    std::vector<std::vector<vtkIdType>> column(static_cast<size_t>(nu + 1));
    column[0].assign(static_cast<size_t>(nv + 1), first);
    column[static_cast<size_t>(nu)].assign(static_cast<size_t>(nv + 1), last);
    for (int i = 1; i < nu; ++i) {
      const double u = double(i) / nu, length = leaflet.closed_length(u, 64);
      for (int j = 0; j <= nv; ++j)
        column[static_cast<size_t>(i)].push_back(add(u, double(j) / nv, j == 0, j == nv, length));
    }
    for (int i = 0; i < nu; ++i)
      for (int j = 0; j < nv; ++j) {
        const vtkIdType a = column[size_t(i)][size_t(j)], b = column[size_t(i + 1)][size_t(j)],
                        c = column[size_t(i + 1)][size_t(j + 1)], d = column[size_t(i)][size_t(j + 1)];
        // Order (u, then v) makes the normal point downstream (+z); checked below.
        if (b != c) {
          const vtkIdType t[3] = {a, b, c};
          polys->InsertNextCell(3, t);
        }
        if (a != d) {
          const vtkIdType t[3] = {a, c, d};
          polys->InsertNextCell(3, t);
        }
      }
  }
  auto valve = vtkSmartPointer<vtkPolyData>::New();
  valve->SetPoints(points);
  valve->SetPolys(polys);
  auto normals = named_array(schema::normals, 3);
  double mean_z = 0;
  for (const auto& n : point_normals(valve)) {
    normals->InsertNextTuple(n.data());
    mean_z += n.z();
  }
  if (mean_z <= 0) throw InternalError("valve template: leaflet normals do not point downstream");
  auto* pd = valve->GetPointData();
  for (vtkDataArray* a : std::initializer_list<vtkDataArray*>{leaflet_id, attachment, free_edge, open, normals})
    pd->AddArray(a);
  pd->SetNormals(normals);

  // Stent and commissures, field data in the template's frame.
  auto stent = named_array(schema::stent_vertices, 3), ring = named_array(schema::stent_ring, 3),
       commissures = named_array("Commissures", 3), radius = named_array("AnnulusRadius", 1);
  for (int k = 0; k < 6; ++k) {
    const Vec2 xy = s.stent_radius * azimuth(rad(s.commissure_angle_deg + 60.0 * k));
    const double p[3] = {xy.x(), xy.y(), s.stent_height};
    stent->InsertNextTuple(p);
  }
  for (long k = 0; k < s.stent_ring_points; ++k) {
    const Vec2 xy = s.stent_radius * azimuth(rad(s.commissure_angle_deg) + 2 * pi * double(k) / double(s.stent_ring_points));
    const double p[3] = {xy.x(), xy.y(), s.stent_height};
    ring->InsertNextTuple(p);
  }
  for (int k = 0; k < 3; ++k) {
    const Vec2 xy = s.annulus_radius * azimuth(rad(s.commissure_angle_deg + 120.0 * k));
    const double p[3] = {xy.x(), xy.y(), s.commissure_height};
    commissures->InsertNextTuple(p);
  }
  radius->InsertNextValue(s.annulus_radius);
  for (vtkDataArray* a : std::initializer_list<vtkDataArray*>{stent, ring, commissures, radius})
    valve->GetFieldData()->AddArray(a);
  set_length_unit(valve, "mm");
  return valve;
}

double coaptation_gap(vtkPolyData* valve) {
  auto* fe = valve->GetPointData()->GetArray(schema::free_edge);
  auto* id = valve->GetPointData()->GetArray(schema::leaflet_id);
  if (!fe || !id) throw InputError("coaptation gap: the valve has no FreeEdge or LeafletId array");
  // Free-edge segments: triangle edges whose two ends are on the free edge.
  struct Segment {
    vtkIdType a, b;
    int leaflet;
  };
  std::vector<Segment> segments;
  auto ids = vtkSmartPointer<vtkIdList>::New();
  for (vtkIdType c = 0; c < valve->GetNumberOfCells(); ++c) {
    valve->GetCellPoints(c, ids);
    for (vtkIdType e = 0; e < 3; ++e) {
      const vtkIdType a = ids->GetId(e), b = ids->GetId((e + 1) % 3);
      if (fe->GetTuple1(a) > 0 && fe->GetTuple1(b) > 0)
        segments.push_back({a, b, static_cast<int>(id->GetTuple1(a))});
    }
  }
  double gap = 0;
  for (vtkIdType p = 0; p < valve->GetNumberOfPoints(); ++p) {
    if (fe->GetTuple1(p) <= 0) continue;
    const int leaflet = static_cast<int>(id->GetTuple1(p));
    const Vec3 x = point_of(valve, p);
    double nearest = 1e30;
    for (const auto& seg : segments)
      if (seg.leaflet != leaflet)
        nearest = std::min(nearest, point_segment_distance(x, point_of(valve, seg.a), point_of(valve, seg.b)));
    gap = std::max(gap, nearest);
  }
  return gap;
}

double open_orifice_fraction(vtkPolyData* valve, const Eigen::Vector3d& centre,
                             const Eigen::Vector3d& axis, double annulus_radius) {
  auto* g = valve->GetPointData()->GetArray(schema::open_displacement);
  if (!g) throw InputError("orifice area: the valve has no OpenDisplacement array");
  const Vec3 n = axis.normalized();
  const Vec3 e1 = (std::abs(n.x()) < 0.9 ? Vec3::UnitX() : Vec3::UnitY()).cross(n).normalized();
  const Vec3 e2 = n.cross(e1);
  // The free lumen in each angular bin reaches the nearest leaflet point of that bin.
  const int bins = 90;
  std::vector<double> r_min(bins, annulus_radius);
  for (vtkIdType p = 0; p < valve->GetNumberOfPoints(); ++p) {
    double d[3];
    g->GetTuple(p, d);
    const Vec3 x = point_of(valve, p) + Vec3(d[0], d[1], d[2]) - centre;
    const double a = std::atan2(x.dot(e2), x.dot(e1)) + pi;
    const int bin = std::min(bins - 1, static_cast<int>(a / (2 * pi) * bins));
    const double r = std::hypot(x.dot(e1), x.dot(e2));
    r_min[size_t(bin)] = std::min(r_min[size_t(bin)], r);
  }
  double area = 0;
  for (double r : r_min) area += 0.5 * r * r * (2 * pi / bins);
  return area / (pi * annulus_radius * annulus_radius);
}

}  // namespace pulmo::synth
