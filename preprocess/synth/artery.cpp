#include "preprocess/synth/artery.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <random>
#include <tuple>

#include <fmt/format.h>
#include <vtkCellData.h>
#include <vtkCleanPolyData.h>
#include <vtkClipPolyData.h>
#include <vtkFieldData.h>
#include <vtkFlyingEdges3D.h>
#include <vtkFloatArray.h>
#include <vtkImageData.h>
#include <vtkPointData.h>
#include <vtkPoints.h>
#include <vtkPolyData.h>
#include <vtkPolyDataConnectivityFilter.h>
#include <vtkTriangleFilter.h>

#include "pipeline/errors.hpp"
#include "pipeline/log.hpp"
#include "pipeline/units.hpp"
#include "preprocess/synth/mesh_checks.hpp"
#include "preprocess/synth/simplify.hpp"
#include "preprocess/synth/synth_math.hpp"

namespace pulmo::synth {

namespace {

Eigen::Matrix3d rotation_zyx(const std::array<double, 3>& deg) {
  return (Eigen::AngleAxisd(rad(deg[0]), Vec3::UnitZ()) *
          Eigen::AngleAxisd(rad(deg[1]), Vec3::UnitY()) *
          Eigen::AngleAxisd(rad(deg[2]), Vec3::UnitX()))
      .toRotationMatrix();
}

nlohmann::json to_json(const Vec3& v) { return {v.x(), v.y(), v.z()}; }

void require(bool ok, const std::string& message) {
  if (!ok) throw InputError(message);
}

}  // namespace

ArteryShape preset_shape(const std::string& name) {
  ArteryShape s;  // the defaults are patient-a
  if (name == "patient-a") return s;
  if (name == "patient-b") {
    s.rvot_diameter = 22;
    s.rvot_length = 10;
    s.annulus_diameter = 20.5;
    s.sinus_height = 13.6;
    s.sinus_bulge = 2.5;
    s.commissure_height = 12.8;
    s.ring_offset = 1.8;
    s.trunk_diameter = 23;
    s.trunk_length = 45;
    s.trunk_bend_deg = 40;
    s.rpa_diameter = 17;
    s.lpa_diameter = 15;
    s.rpa_length = 36;
    s.lpa_length = 27;
    s.bifurcation_angle_deg = 115;
    s.rpa_angle_share = 0.6;
    s.branch_plane_deg = 75;
    s.blend_radius = 3.5;
    s.commissure_angle_deg = -35;
    s.rotation_deg = {{-15, 25, -20}};
    s.origin = Vec3(-5, 30, 90);
    return s;
  }
  if (name == "tree") {  // patient-a's root, RPA and LPA, then three generations of Murray splits
    s.generations = 4;
    return s;
  }
  throw InputError(fmt::format("unknown preset '{}' (valid: patient-a, patient-b, tree)", name));
}

void validate(const ArteryShape& s, const ArteryMeshing& m, const LandmarkOptions& lm) {
  const std::pair<const char*, double> sizes[] = {
      {"rvot_diameter", s.rvot_diameter},   {"rvot_length", s.rvot_length},
      {"annulus_diameter", s.annulus_diameter}, {"sinus_height", s.sinus_height},
      {"commissure_height", s.commissure_height}, {"trunk_diameter", s.trunk_diameter},
      {"trunk_length", s.trunk_length},     {"rpa_diameter", s.rpa_diameter},
      {"lpa_diameter", s.lpa_diameter},     {"rpa_length", s.rpa_length},
      {"lpa_length", s.lpa_length}};
  for (const auto& [name, value] : sizes)
    require(std::isfinite(value) && value > 0,
            fmt::format("artery/{} = {} mm: a dimension must be positive", name, value));
  require(s.sinus_bulge >= 0 && s.ring_offset >= 0 && s.blend_radius >= 0,
          "artery/sinus_bulge, ring_offset and blend_radius must not be negative");
  const double r_trunk = 0.5 * s.trunk_diameter;
  for (const auto& [name, d] : {std::pair<const char*, double>{"rpa_diameter", s.rpa_diameter},
                                {"lpa_diameter", s.lpa_diameter}})
    require(d < s.trunk_diameter,
            fmt::format("artery/{} = {} mm is not smaller than artery/trunk_diameter = {} mm: "
                        "a branch cannot be as wide as the trunk it leaves",
                        name, d, s.trunk_diameter));
  require(s.annulus_diameter <= 1.2 * s.trunk_diameter && s.annulus_diameter >= 0.6 * s.trunk_diameter,
          fmt::format("artery/annulus_diameter = {} mm must lie between 0.6 and 1.2 times the "
                      "trunk diameter ({} mm)", s.annulus_diameter, s.trunk_diameter));
  require(s.sinus_bulge < 0.5 * s.annulus_diameter,
          fmt::format("artery/sinus_bulge = {} mm must be below the annulus radius", s.sinus_bulge));
  require(0.5 * s.sinus_height < 0.5 * s.annulus_diameter + s.sinus_bulge,
          "artery/sinus_height must be below the annulus diameter plus twice the sinus bulge");
  require(s.commissure_height < s.sinus_height + s.ring_offset,
          fmt::format("artery/commissure_height = {} mm must lie below the ring plane "
                      "(sinus_height + ring_offset = {} mm)",
                      s.commissure_height, s.sinus_height + s.ring_offset));
  require(s.trunk_length - s.sinus_height - s.ring_offset >= 2 * r_trunk,
          fmt::format("artery/trunk_length = {} mm leaves less than two trunk radii of tube "
                      "past the ring plane", s.trunk_length));
  require(s.bifurcation_angle_deg >= 30 && s.bifurcation_angle_deg <= 160,
          "artery/bifurcation_angle must lie in [30, 160] degrees");
  require(s.rpa_angle_share > 0.2 && s.rpa_angle_share < 0.8,
          "artery/rpa_angle_share must lie in (0.2, 0.8)");
  require(std::abs(s.trunk_bend_deg) <= 90, "artery/trunk_bend must lie in [-90, 90] degrees");
  const double r_min = 0.5 * std::min({s.rpa_diameter, s.lpa_diameter, s.annulus_diameter});
  for (const auto& [name, len, d] : {std::tuple<const char*, double, double>{"rpa_length", s.rpa_length, s.rpa_diameter},
                                     {"lpa_length", s.lpa_length, s.lpa_diameter}})
    require(len >= 1.5 * d,
            fmt::format("artery/{} = {} mm is shorter than three radii of its branch ({} mm)", name, len, 1.5 * d));
  require(m.surface_noise >= 0 && m.surface_noise <= 0.1 * r_min,
          fmt::format("mesh/surface_noise = {} mm must lie in [0, {:.2f}] mm (10% of the smallest "
                      "radius, {} mm): larger noise folds the surface",
                      m.surface_noise, 0.1 * r_min, r_min));
  require(lm.noise >= 0 && lm.noise < 0.25 * r_min,
          fmt::format("landmarks/noise = {} mm must lie in [0, {:.2f}) mm (a quarter of the smallest "
                      "radius, {} mm)", lm.noise, 0.25 * r_min, r_min));
  require(m.grid_spacing > 0 && m.grid_spacing <= 0.1 * r_min,
          fmt::format("mesh/grid_spacing = {} mm must lie in (0, {:.2f}] mm (a tenth of the "
                      "smallest radius)", m.grid_spacing, 0.1 * r_min));
  if (s.generations > 1) validate_tree(s, m);
}

// ---------------------------------------------------------------- centrelines

Vec3 ArteryModel::Curve::at(double s) const {
  const auto it = std::lower_bound(arclength.begin(), arclength.end(), s);
  if (it == arclength.begin()) return points.front();
  if (it == arclength.end()) return points.back();
  const size_t i = static_cast<size_t>(it - arclength.begin());
  const double w = (s - arclength[i - 1]) / (arclength[i] - arclength[i - 1]);
  return (1 - w) * points[i - 1] + w * points[i];
}

Vec3 ArteryModel::Curve::tangent_at(double s) const {
  const auto it = std::lower_bound(arclength.begin(), arclength.end(), s);
  const size_t i = std::min(static_cast<size_t>(it - arclength.begin()), tangents.size() - 1);
  return tangents[i];
}

ArteryModel::ArteryModel(const ArteryShape& shape) : shape_(shape) {
  rotation_ = rotation_zyx(shape.rotation_deg);
  build_trunk();
  build_branches();
  build_sinuses();
  if (shape.generations > 1) build_tree();
}

long ArteryModel::outlet_count() const { return tree_ ? 1L << shape_.generations : 2L; }

// RVOT, annulus and root are straight along local z (so the valve has one axis); the
// trunk then turns by trunk_bend in the x-z plane, its curvature growing linearly.
void ArteryModel::build_trunk() {
  const auto& s = shape_;
  const double za = annulus_z(), zr = ring_z(), zb = s.rvot_length + s.trunk_length;
  const double r_rvot = 0.5 * s.rvot_diameter, r_ann = 0.5 * s.annulus_diameter,
               r_trunk = 0.5 * s.trunk_diameter;
  const double taper = std::min(6.0, 0.6 * s.rvot_length);
  const double ds = 0.25;
  Vec3 p(0, 0, -extension_);
  for (double z = -extension_; z <= zb + 1e-9; z += ds) {
    const double w = z <= zr ? 0.0 : (z - zr) / (zb - zr);
    const double phi = rad(s.trunk_bend_deg) * w * w;
    const Vec3 t(-std::sin(phi), 0, std::cos(phi));
    if (!trunk_.points.empty()) p += ds * 0.5 * (t + trunk_.tangents.back());
    double r = r_rvot + (r_ann - r_rvot) * smoothstep(za - taper, za, z);
    if (z > za) r = r_ann + (r_trunk - r_ann) * smoothstep(za, za + s.sinus_height, z);
    trunk_.points.push_back(p);
    trunk_.tangents.push_back(t);
    trunk_.arclength.push_back(z);
    trunk_.radius.push_back(r);
  }
  trunk_spheres_ = spheres_along(trunk_);
}

// Each branch leaves the end of the trunk along its tangent, turns on a circular arc
// towards its direction in the bifurcation plane, and runs straight to its outlet. Its
// radius narrows from about the trunk's to its own over the first 40 % of its length.
void ArteryModel::build_branches() {
  const auto& s = shape_;
  const Vec3 b = trunk_.points.back(), t = trunk_.tangents.back();
  const double phi = rad(s.trunk_bend_deg);
  const Vec3 n(-std::cos(phi), 0, -std::sin(phi));  // the bend's curvature direction
  const Vec3 binormal = t.cross(n);
  const Vec3 e = std::cos(rad(s.branch_plane_deg)) * n + std::sin(rad(s.branch_plane_deg)) * binormal;
  bifurcation_plane_e_ = e;
  const double r_trunk = 0.5 * s.trunk_diameter;
  // In a tree the RPA and LPA end where their daughters begin: no extension past an outlet.
  const double extension = s.generations > 1 ? 0.0 : extension_;
  auto build = [&](Curve& c, double angle, double sign, double diameter, double length) {
    const Vec3 w = sign * e;
    const double r_branch = 0.5 * diameter;
    const double r_start = std::max(r_branch, 0.8 * r_trunk);
    const double turn = 1.2 * r_branch;
    const double arc = angle * turn;
    const Vec3 d = std::cos(angle) * t + std::sin(angle) * w;
    const Vec3 arc_end = b + turn * (std::sin(angle) * t + (1 - std::cos(angle)) * w);
    const double ds = 0.25;
    for (double sl = -0.5 * r_trunk; sl <= length + extension + 1e-9; sl += ds) {
      Vec3 p, tan;
      if (sl <= 0) {
        p = b + sl * t, tan = t;
      } else if (sl <= arc) {
        const double a = sl / turn;
        p = b + turn * (std::sin(a) * t + (1 - std::cos(a)) * w);
        tan = std::cos(a) * t + std::sin(a) * w;
      } else {
        p = arc_end + (sl - arc) * d, tan = d;
      }
      c.points.push_back(p);
      c.tangents.push_back(tan);
      c.arclength.push_back(sl);
      c.radius.push_back(r_start + (r_branch - r_start) * smoothstep(0, 0.4 * length, sl));
    }
  };
  const double total = rad(s.bifurcation_angle_deg);
  build(rpa_, s.rpa_angle_share * total, 1.0, s.rpa_diameter, s.rpa_length);
  build(lpa_, (1 - s.rpa_angle_share) * total, -1.0, s.lpa_diameter, s.lpa_length);
  rpa_spheres_ = spheres_along(rpa_);
  lpa_spheres_ = spheres_along(lpa_);
}

// Each sinus (centred between two commissures) is three overlapping spheres, smoothly
// united, poking `sinus_bulge` out of the root: a lobe about 70 degrees wide whose
// bulge vanishes before the sino-tubular junction.
void ArteryModel::build_sinuses() {
  const auto& s = shape_;
  const double zc = annulus_z() + 0.5 * s.sinus_height;
  const double rb = 0.5 * s.sinus_height;
  const double r_root = trunk_.radius[static_cast<size_t>(
      std::lower_bound(trunk_.arclength.begin(), trunk_.arclength.end(), zc) - trunk_.arclength.begin())];
  for (int k = 0; k < 3; ++k) {
    const double centre_angle = rad(s.commissure_angle_deg + 60 + 120 * k);
    for (int j = -1; j <= 1; ++j) {
      const double bulge = j == 0 ? s.sinus_bulge : 0.7 * s.sinus_bulge;
      const double a = centre_angle + j * rad(18);
      const double d = r_root + bulge - rb;
      sinus_spheres_.push_back({Vec3(d * std::cos(a), d * std::sin(a), zc), rb});
    }
  }
}

std::vector<ArteryModel::Sphere> ArteryModel::spheres_along(const Curve& c) {
  std::vector<Sphere> out;
  double next = c.arclength.front();
  for (size_t i = 0; i < c.points.size(); ++i) {
    if (c.arclength[i] + 1e-9 < next && i + 1 != c.points.size()) continue;
    out.push_back({c.points[i], c.radius[i]});
    next = c.arclength[i] + std::min(0.5, 0.04 * c.radius[i]);
  }
  return out;
}

// ---------------------------------------------------------------- implicit lumen

double ArteryModel::lumen_local(const Vec3& x) const {
  if (tree_) return tree_lumen(x, nullptr);
  auto nearest = [&](const std::vector<Sphere>& spheres) {
    double f = 1e30;
    for (const auto& sp : spheres) f = std::min(f, (x - sp.centre).norm() - sp.radius);
    return f;
  };
  const Blends k = blends_of(shape_);
  double sinus = 1e30;
  for (const auto& sp : sinus_spheres_) sinus = smooth_min(sinus, (x - sp.centre).norm() - sp.radius, 2.0);
  const double root = smooth_min(nearest(trunk_spheres_), sinus, k.sinus);
  const double branches = smooth_min(nearest(rpa_spheres_), nearest(lpa_spheres_), k.carina);
  return smooth_min(root, branches, k.bifurcation);
}

vtkSmartPointer<vtkImageData> ArteryModel::sample_local(double h, double noise, long seed) const {
  if (tree_) throw InternalError("sample_local: a tree is sampled zone by zone (build_surface)");
  const double band = 10.0;  // beyond every blend radius: the far field is clamped here
  Vec3 lo = Vec3::Constant(1e30), hi = Vec3::Constant(-1e30);
  for (const auto* group : {&trunk_spheres_, &rpa_spheres_, &lpa_spheres_, &sinus_spheres_})
    for (const auto& sp : *group) {
      lo = lo.cwiseMin(sp.centre - Vec3::Constant(sp.radius + 3 * h));
      hi = hi.cwiseMax(sp.centre + Vec3::Constant(sp.radius + 3 * h));
    }
  // Offset the grid by a fraction of a voxel so that no cut plane runs along grid lines
  // (contour vertices lined up on the plane would leave needles at the open ends).
  lo -= Vec3(0.37, 0.29, 0.41) * h;
  int dims[3];
  for (int a = 0; a < 3; ++a) dims[a] = static_cast<int>(std::ceil((hi[a] - lo[a]) / h)) + 1;
  const size_t n = static_cast<size_t>(dims[0]) * dims[1] * dims[2];
  auto index = [&](int i, int j, int k) {
    return static_cast<size_t>(i) + static_cast<size_t>(dims[0]) * (j + static_cast<size_t>(dims[1]) * k);
  };
  // Splat each sphere into the voxels within band of it: field = min (or smooth min).
  log::Progress progress("sampling the lumen (spheres)",
                         static_cast<long>(trunk_spheres_.size() + rpa_spheres_.size() + lpa_spheres_.size() +
                                           sinus_spheres_.size()));
  auto splat = [&](const std::vector<Sphere>& spheres, std::vector<float>& field, double k_smooth) {
    for (const auto& sp : spheres) {
      progress.step();
      int i0[3], i1[3];
      for (int a = 0; a < 3; ++a) {
        i0[a] = std::max(0, static_cast<int>(std::floor((sp.centre[a] - sp.radius - band - lo[a]) / h)));
        i1[a] = std::min(dims[a] - 1, static_cast<int>(std::ceil((sp.centre[a] + sp.radius + band - lo[a]) / h)));
      }
      for (int kz = i0[2]; kz <= i1[2]; ++kz)
        for (int jy = i0[1]; jy <= i1[1]; ++jy)
          for (int ix = i0[0]; ix <= i1[0]; ++ix) {
            const Vec3 x(lo[0] + ix * h, lo[1] + jy * h, lo[2] + kz * h);
            const double d = (x - sp.centre).norm() - sp.radius;
            float& f = field[index(ix, jy, kz)];
            f = static_cast<float>(k_smooth > 0 ? smooth_min(f, d, k_smooth) : std::min<double>(f, d));
          }
    }
  };
  std::vector<float> trunk(n, band), rpa(n, band), lpa(n, band), sinus(n, band);
  splat(trunk_spheres_, trunk, 0);
  splat(rpa_spheres_, rpa, 0);
  splat(lpa_spheres_, lpa, 0);
  splat(sinus_spheres_, sinus, 2.0);
  progress.finish();

  auto image = vtkSmartPointer<vtkImageData>::New();
  image->SetDimensions(dims);
  image->SetOrigin(lo.data());
  image->SetSpacing(h, h, h);
  auto values = vtkSmartPointer<vtkFloatArray>::New();
  values->SetName("lumen");
  values->SetNumberOfValues(static_cast<vtkIdType>(n));
  const Blends k = blends_of(shape_);
  const ValueNoise roughness(noise_length, seed);
  for (size_t i = 0; i < n; ++i) {
    const double root = smooth_min(trunk[i], sinus[i], k.sinus);
    const double branches = smooth_min(rpa[i], lpa[i], k.carina);
    double f = smooth_min(root, branches, k.bifurcation);
    if (noise > 0 && std::abs(f) < 3) {
      const size_t ix = i % static_cast<size_t>(dims[0]), iy = (i / static_cast<size_t>(dims[0])) % static_cast<size_t>(dims[1]),
                   iz = i / (static_cast<size_t>(dims[0]) * static_cast<size_t>(dims[1]));
      f += noise * roughness(lo + h * Vec3(double(ix), double(iy), double(iz)));
    }
    values->SetValue(static_cast<vtkIdType>(i), static_cast<float>(f));
  }
  image->GetPointData()->SetScalars(values);
  return image;
}

// ---------------------------------------------------------------- open boundaries

std::vector<OpenBoundary> ArteryModel::boundaries() const {
  if (tree_) return tree_boundaries();
  std::vector<OpenBoundary> out;
  out.push_back({"inlet", to_patient(Vec3::Zero()), dir_to_patient(-Vec3::UnitZ()), shape_.rvot_diameter});
  auto outlet = [&](const std::string& name, const Curve& c, double length, double diameter) {
    out.push_back({name, to_patient(c.at(length)), dir_to_patient(c.tangent_at(length)), diameter});
  };
  outlet("outlet_rpa", rpa_, shape_.rpa_length, shape_.rpa_diameter);
  outlet("outlet_lpa", lpa_, shape_.lpa_length, shape_.lpa_diameter);
  return out;
}

// Positive on the kept side of each cut plane, near that opening only (so a plane never
// cuts another part of the vessel); +100 far from every opening.
double ArteryModel::clip_scalar_local(const Vec3& x, Vec3* gradient) const {
  double s = 100;
  Vec3 g = Vec3::Zero();
  const double r_rvot = 0.5 * shape_.rvot_diameter;
  if (x.head<2>().norm() < 1.5 * r_rvot && x.z() < annulus_z() && x.z() < s) s = x.z(), g = Vec3::UnitZ();
  auto outlet = [&](const Curve& c, double length, double diameter) {
    const Vec3 centre = c.at(length), t = c.tangent_at(length);
    if ((x - centre).norm() < std::max(1.5 * diameter, diameter + 2 * extension_) && (centre - x).dot(t) < s)
      s = (centre - x).dot(t), g = -t;
  };
  outlet(rpa_, shape_.rpa_length, shape_.rpa_diameter);
  outlet(lpa_, shape_.lpa_length, shape_.lpa_diameter);
  if (gradient) *gradient = g;
  return s;
}

// ---------------------------------------------------------------- surface

namespace {

}  // namespace

// Moves each vertex i by (factor - 1) offset[i] along the unit gradient of the lumen
// function (the calibration step shared by calibrate_roughness and calibrate_tree_roughness).
void ArteryModel::move_along_lumen_gradient(vtkPoints* points, const std::vector<double>& offset,
                                            double factor) const {
  const vtkIdType n = points->GetNumberOfPoints();
  const double e = 1e-3;
  for (vtkIdType i = 0; i < n; ++i) {
    double p[3];
    points->GetPoint(i, p);
    const Vec3 x(p[0], p[1], p[2]);
    Vec3 grad;
    for (int a = 0; a < 3; ++a)
      grad[a] = (lumen_local(x + e * Vec3::Unit(a)) - lumen_local(x - e * Vec3::Unit(a))) / (2 * e);
    if (grad.norm() < 1e-6) continue;
    const Vec3 q = x + (factor - 1) * offset[static_cast<size_t>(i)] * grad.normalized();
    points->SetPoint(i, q.data());
  }
  points->Modified();
}

// Decimation keeps the tips of the bumps more often than the flats between them, so the
// wall's RMS distance from the noise-free lumen comes out about 20 % above the noise
// field's. Scaling each vertex's offset along the lumen gradient makes that RMS equal
// to `sigma`, the documented meaning of mesh/surface_noise (moves of a few 0.01 mm).
void ArteryModel::calibrate_roughness(vtkPolyData* surface, double sigma) const {
  if (sigma <= 0) return;
  auto* points = surface->GetPoints();
  const vtkIdType n = points->GetNumberOfPoints();
  std::vector<double> offset(static_cast<size_t>(n));
  double sq = 0;
  for (vtkIdType i = 0; i < n; ++i) {
    double p[3];
    points->GetPoint(i, p);
    offset[static_cast<size_t>(i)] = lumen_local(Vec3(p[0], p[1], p[2]));
    sq += offset[static_cast<size_t>(i)] * offset[static_cast<size_t>(i)];
  }
  const double rms = std::sqrt(sq / static_cast<double>(std::max<vtkIdType>(n, 1)));
  if (rms <= 0) return;
  move_along_lumen_gradient(points, offset, sigma / rms);
  log::verbose("surface roughness: RMS {:.3f} mm before calibration, {:.3f} mm requested", rms, sigma);
}

namespace {

vtkSmartPointer<vtkPolyData> decimated(vtkPolyData* open, double reduction) {
  return simplify_surface(open, 1.0 - reduction);
}

}  // namespace

vtkSmartPointer<vtkPolyData> ArteryModel::in_patient_frame(vtkPolyData* local) const {
  auto points = vtkSmartPointer<vtkPoints>::New();
  points->SetDataTypeToFloat();
  points->SetNumberOfPoints(local->GetNumberOfPoints());
  for (vtkIdType i = 0; i < local->GetNumberOfPoints(); ++i) {
    double p[3];
    local->GetPoint(i, p);
    const Vec3 q = to_patient(Vec3(p[0], p[1], p[2]));
    points->SetPoint(i, q.data());
  }
  auto out = vtkSmartPointer<vtkPolyData>::New();
  out->SetPoints(points);
  out->SetPolys(local->GetPolys());
  return out;
}

vtkSmartPointer<vtkPolyData> ArteryModel::build_surface(const ArteryMeshing& m) const {
  if (tree_) return build_tree_surface(m);
  log::info("sampling the implicit lumen on a {} mm grid", m.grid_spacing);
  auto image = sample_local(m.grid_spacing, m.surface_noise, m.seed);
  auto contour = vtkSmartPointer<vtkFlyingEdges3D>::New();
  contour->SetInputData(image);
  contour->SetValue(0, 0.0);
  contour->ComputeNormalsOff();
  contour->ComputeGradientsOff();
  contour->ComputeScalarsOff();
  contour->Update();
  vtkSmartPointer<vtkPolyData> closed = contour->GetOutput();
  if (closed->GetNumberOfCells() == 0) throw NumericalError("the implicit lumen has no iso-surface");

  // Open the three ends with the cut planes.
  auto clip_values = vtkSmartPointer<vtkFloatArray>::New();
  clip_values->SetName("clip");
  clip_values->SetNumberOfValues(closed->GetNumberOfPoints());
  // A contour vertex almost on a cut plane would leave a sliver triangle beside the cut:
  // such vertices slide along the wall (along the plane normal) to 0.3 voxel off it.
  const double keep_off = 0.3 * m.grid_spacing;
  for (vtkIdType i = 0; i < closed->GetNumberOfPoints(); ++i) {
    double p[3];
    closed->GetPoint(i, p);
    Vec3 x(p[0], p[1], p[2]), normal;
    double value = clip_scalar_local(x, &normal);
    if (std::abs(value) < keep_off) {
      const double target = value >= 0 ? keep_off : -keep_off;
      x += (target - value) * normal;
      closed->GetPoints()->SetPoint(i, x.data());
      value = target;
    }
    clip_values->SetValue(i, static_cast<float>(value));
  }
  closed->GetPointData()->SetScalars(clip_values);
  auto clip = vtkSmartPointer<vtkClipPolyData>::New();
  clip->SetInputData(closed);
  clip->SetValue(0.0);
  auto triangles = vtkSmartPointer<vtkTriangleFilter>::New();
  triangles->SetInputConnection(clip->GetOutputPort());
  auto clean = vtkSmartPointer<vtkCleanPolyData>::New();
  clean->SetInputConnection(triangles->GetOutputPort());
  clean->SetTolerance(1e-5);  // merges the slivers the cut leaves next to grid points
  auto largest = vtkSmartPointer<vtkPolyDataConnectivityFilter>::New();
  largest->SetInputConnection(clean->GetOutputPort());
  largest->SetExtractionModeToLargestRegion();
  auto clean2 = vtkSmartPointer<vtkCleanPolyData>::New();
  clean2->SetInputConnection(largest->GetOutputPort());
  clean2->Update();
  vtkSmartPointer<vtkPolyData> open = clean2->GetOutput();
  log::info("contoured surface: {} triangles before decimation", open->GetNumberOfCells());

  // Edge collapse (CGAL, Lindstrom-Turk) leaves the uneven triangle sizes a segmentation
  // export has, keeps the surface manifold and the open ends planar. It does not rule
  // out a fold on a rough surface: each result is checked (manifold, three loops, no
  // self-intersection), and a slightly smaller reduction is tried if it is not clean.
  const double current = static_cast<double>(open->GetNumberOfCells());
  const double reduction = std::clamp(1.0 - static_cast<double>(m.target_triangles) / current, 0.0, 0.95);
  log::info("simplifying {} triangles to about {} (CGAL edge collapse)", open->GetNumberOfCells(),
            static_cast<long>(current * (1 - reduction)));
  vtkSmartPointer<vtkPolyData> surface;
  SurfaceCheck check;
  const int attempts = 8;
  for (int attempt = 0; attempt < attempts; ++attempt) {
    surface = decimated(open, reduction * (1.0 - 0.015 * attempt));
    orient_outward(surface, [this](const Vec3& x) { return lumen_local(x); });
    calibrate_roughness(surface, m.surface_noise);
    surface = in_patient_frame(surface);  // checked as written: rotated, single precision
    check = check_surface(surface, true);
    if (check.clean() && check.boundary_loops == 3) break;
    log::verbose("decimation attempt {} left {} non-manifold edges (first at {:.2f} {:.2f} {:.2f}, "
                 "patient frame, mm), {} non-manifold vertices, self-intersections: {}; retrying", attempt,
                 check.nonmanifold_edges, check.first_problem.x(), check.first_problem.y(), check.first_problem.z(),
                 check.nonmanifold_vertices, check.self_intersects ? "yes" : "no");
  }
  if (!check.clean() || check.boundary_loops != 3)
    throw NumericalError(fmt::format(
        "the decimated artery is not a clean open surface after {} attempts ({} boundary loops, "
        "{} non-manifold edges, {} non-manifold vertices, self-intersections: {}); change "
        "mesh/target_triangles, mesh/grid_spacing or mesh/surface_noise", attempts,
        check.boundary_loops, check.nonmanifold_edges, check.nonmanifold_vertices,
        check.self_intersects ? "yes" : "no"));

  set_length_unit(surface, "mm");
  return surface;
}

// ---------------------------------------------------------------- landmarks

Vec3 ArteryModel::wall_point_local(const Vec3& from, const Vec3& direction) const {
  const Vec3 u = direction.normalized();
  double t0 = 0, t1 = 0;
  while (lumen_local(from + t1 * u) < 0) {
    t0 = t1;
    t1 += 0.2;
    if (t1 > 100) throw InternalError("a landmark ray never left the lumen");
  }
  for (int it = 0; it < 50; ++it) {
    const double mid = 0.5 * (t0 + t1);
    (lumen_local(from + mid * u) < 0 ? t0 : t1) = mid;
  }
  return from + 0.5 * (t0 + t1) * u;
}

double ArteryModel::ring_radius() const {
  return (wall_point_local(Vec3(0, 0, ring_z()), Vec3::UnitX()) - Vec3(0, 0, ring_z())).norm();
}

Landmarks ArteryModel::exact_landmarks() const {
  Landmarks lm;
  auto azimuth = [](double deg) { return Vec3(std::cos(rad(deg)), std::sin(rad(deg)), 0); };
  const Vec3 ring(0, 0, ring_z()), comm(0, 0, annulus_z() + shape_.commissure_height);
  for (int k = 0; k < 6; ++k)
    lm.stent_vertices[static_cast<size_t>(k)] =
        to_patient(wall_point_local(ring, azimuth(shape_.commissure_angle_deg + 60 * k)));
  for (int k = 0; k < 3; ++k)
    lm.commissures[static_cast<size_t>(k)] =
        to_patient(wall_point_local(comm, azimuth(shape_.commissure_angle_deg + 120 * k)));
  lm.ring_point = to_patient(ring);
  lm.ring_normal = dir_to_patient(Vec3::UnitZ());
  return lm;
}

Landmarks perturb_landmarks(const Landmarks& exact, double noise, double ring_radius, long seed) {
  Landmarks lm = exact;
  if (noise <= 0) return lm;
  std::mt19937_64 rng(static_cast<unsigned long>(seed));
  std::normal_distribution<double> normal(0.0, noise / std::sqrt(3.0));
  auto jitter = [&]() { return Vec3(normal(rng), normal(rng), normal(rng)); };
  for (auto& p : lm.stent_vertices) p += jitter();
  for (auto& p : lm.commissures) p += jitter();
  lm.ring_point += jitter();
  lm.ring_normal = (lm.ring_normal + jitter() / ring_radius).normalized();
  return lm;
}

nlohmann::json landmarks_json(const Landmarks& lm, double noise, long seed) {
  nlohmann::json j;
  j["unit"] = "mm";
  j["frame"] = "patient";
  j["noise_mm"] = noise;
  j["seed"] = seed;
  j["stent_vertices"] = nlohmann::json::array();
  for (const auto& p : lm.stent_vertices) j["stent_vertices"].push_back(to_json(p));
  j["commissures"] = nlohmann::json::array();
  for (const auto& p : lm.commissures) j["commissures"].push_back(to_json(p));
  j["ring_plane"] = {{"point", to_json(lm.ring_point)}, {"normal", to_json(lm.ring_normal)}};
  j["conventions"] =
      "stent vertex 2k lies at the azimuth of commissure k; the order is right-handed about the "
      "ring normal (counter-clockwise seen from downstream), which points downstream (RVOT to "
      "pulmonary artery)";
  return j;
}

std::vector<Section> ArteryModel::mid_sections() const {
  const double s_trunk = 0.5 * (ring_z() + shape_.rvot_length + shape_.trunk_length);
  std::vector<Section> out;
  out.push_back({"trunk", to_patient(trunk_.at(s_trunk)), dir_to_patient(trunk_.tangent_at(s_trunk)),
                 shape_.trunk_diameter});
  out.push_back({"rpa", to_patient(rpa_.at(0.5 * shape_.rpa_length)),
                 dir_to_patient(rpa_.tangent_at(0.5 * shape_.rpa_length)), shape_.rpa_diameter});
  out.push_back({"lpa", to_patient(lpa_.at(0.5 * shape_.lpa_length)),
                 dir_to_patient(lpa_.tangent_at(0.5 * shape_.lpa_length)), shape_.lpa_diameter});
  return out;
}

nlohmann::json ArteryModel::truth(const Landmarks& exact) const {
  const auto& s = shape_;
  nlohmann::json j;
  j["unit"] = "mm";
  j["frame"] = "patient";
  j["note"] = "ground truth of pulmo-synth artery; no pipeline stage reads this file";
  nlohmann::json rot = nlohmann::json::array();
  for (int r = 0; r < 3; ++r) rot.push_back({rotation_(r, 0), rotation_(r, 1), rotation_(r, 2)});
  j["valve_frame"] = {{"rotation", rot},
                      {"origin", to_json(s.origin)},
                      {"meaning", "p_patient = rotation * p_local + origin; local z is the valve axis "
                                  "(downstream), local x the reference of the angles, local origin "
                                  "the RVOT inlet centre"}};
  const Vec3 axis = dir_to_patient(Vec3::UnitZ());
  std::vector<double> comm_angles, stent_angles, sinus_angles;
  for (int k = 0; k < 3; ++k) comm_angles.push_back(s.commissure_angle_deg + 120 * k);
  for (int k = 0; k < 6; ++k) stent_angles.push_back(s.commissure_angle_deg + 60 * k);
  for (int k = 0; k < 3; ++k) sinus_angles.push_back(s.commissure_angle_deg + 60 + 120 * k);
  j["valve"] = {
      {"centre", to_json(to_patient(Vec3(0, 0, ring_z())))},
      {"centre_meaning", "centre of the ring (stent) plane, on the valve axis"},
      {"annulus_centre", to_json(to_patient(Vec3(0, 0, annulus_z())))},
      {"axis", to_json(axis)},
      {"annulus_radius", 0.5 * s.annulus_diameter},
      {"ring_radius", ring_radius()},
      {"commissure_height", s.commissure_height},
      {"ring_height", ring_z() - annulus_z()},
      {"sinus_height", s.sinus_height},
      {"angle_reference", to_json(dir_to_patient(Vec3::UnitX()))},
      {"angle_meaning", "azimuths in degrees, right-handed about the axis (counter-clockwise seen "
                        "from downstream), from angle_reference"},
      {"commissure_angles_deg", comm_angles},
      {"stent_vertex_angles_deg", stent_angles},
      {"sinus_angles_deg", sinus_angles}};
  j["diameters"] = {{"rvot", s.rvot_diameter}, {"annulus", s.annulus_diameter},
                    {"trunk", s.trunk_diameter}, {"rpa", s.rpa_diameter}, {"lpa", s.lpa_diameter}};
  j["lengths"] = {{"rvot", s.rvot_length}, {"trunk", s.trunk_length}, {"rpa", s.rpa_length},
                  {"lpa", s.lpa_length}};
  j["bifurcation"] = {{"point", to_json(to_patient(trunk_.points.back()))},
                      {"angle_deg", s.bifurcation_angle_deg},
                      {"trunk_bend_deg", s.trunk_bend_deg}};
  j["sections"] = nlohmann::json::array();
  for (const auto& sec : mid_sections())
    j["sections"].push_back({{"name", sec.name}, {"centre", to_json(sec.centre)},
                             {"tangent", to_json(sec.tangent)}, {"diameter", sec.diameter}});
  j["boundaries"] = nlohmann::json::array();
  for (const auto& b : boundaries())
    j["boundaries"].push_back({{"name", b.name}, {"centre", to_json(b.centre)},
                               {"outward_normal", to_json(b.outward_normal)}, {"diameter", b.diameter}});
  j["landmarks_exact"] = landmarks_json(exact, 0.0, 0);
  if (tree_) add_tree_truth(j);
  return j;
}

ArteryOutputs generate_artery(const ArteryShape& shape, const ArteryMeshing& meshing,
                              const LandmarkOptions& lm) {
  validate(shape, meshing, lm);
  ArteryModel model(shape);
  ArteryOutputs out;
  out.surface = model.build_surface(meshing);
  const auto check = check_surface(out.surface, true);
  log::info("artery surface: {} points, {} triangles, {} boundary loops, {} non-manifold edges, "
            "{} non-manifold vertices, self-intersections: {}",
            out.surface->GetNumberOfPoints(), out.surface->GetNumberOfCells(), check.boundary_loops,
            check.nonmanifold_edges, check.nonmanifold_vertices, check.self_intersects ? "yes" : "none");
  if (check.boundary_loops != 1 + model.outlet_count() || check.nonmanifold_edges || check.nonmanifold_vertices ||
      check.inconsistent_edges || check.self_intersects)
    throw NumericalError(fmt::format(
        "the generated artery is not a clean open surface ({} boundary loops, {} non-manifold "
        "edges, {} non-manifold vertices, self-intersections: {}); lower mesh/surface_noise or "
        "mesh/grid_spacing", check.boundary_loops, check.nonmanifold_edges,
        check.nonmanifold_vertices, check.self_intersects ? "yes" : "no"));
  out.exact = model.exact_landmarks();
  out.noisy = perturb_landmarks(out.exact, lm.noise, model.ring_radius(), lm.seed);
  out.truth = model.truth(out.exact);
  return out;
}

}  // namespace pulmo::synth
