// The pulmonary-artery tree of pulmo-synth: patient-a's root, trunk, RPA and LPA,
// then generations of uneven Murray bifurcations, each outlet opened by its own plane.
//
// Geometry. A vessel of generation g < artery/generations splits into a major and a minor
// daughter with r_parent^3 = r_major^3 + r_minor^3 and r_minor = k r_major (k: the split
// ratio, tree_split()), at Murray's optimal angles (minimum power and volume, Zamir 1976):
//   cos a_major = (r_p^4 + r_M^4 - r_m^4) / (2 r_p^2 r_M^2),  and symmetrically for the minor.
// A daughter leaves its parent's end like the RPA leaves the trunk (an arc of radius 1.2 r,
// the radius narrowing from max(r, 0.8 r_parent) over the first 40 % of its length) and is
// branch_length_ratio r + 1.5 r_parent long (the 1.5 r_parent lie inside the junction).
// Placement: the daughters' plane contains the normal of the parent's own bifurcation plane
// (90 degrees from it), then rotates in 30-degree steps, and the visible length shortens
// (1, 0.8, 0.6, 0.45), until neither daughter comes closer to any non-adjacent vessel than
// a margin (the smooth-union radius of their nearest common ancestor + 0.5 mm); among the
// rotations that pass, the one leaving most room ahead of the daughters wins. All of it is
// deterministic.
//
// Lumen function. Each vessel is a union of spheres along its centreline; the subtrees are
// joined by the patients' polynomial smooth minimum, bottom-up (a vessel with the smooth
// union of its two daughters; radius blend_radius r_minor / r_narrower-of-RPA-and-LPA, the
// carina 0.75 of it; the pulmonary bifurcation and the root exactly as for the patients).
// Each vessel's distance is clamped a band beyond its blends, and a clamped value takes no
// part in a smooth union (the placement margin guarantees it would not). The roughness
// field is scaled by min(1, r / 4 mm), blended across junctions with the smooth minimum's
// own weights.
//
// Contouring. The grid spacing follows the radius: a vessel needs at most r / 4 (and the
// first part of each daughter r_daughter / 2.5), quantised to mesh/grid_spacing 2^(-l/2).
// Connected vessels of one level form a zone; a zone boundary is a plane normal to a vessel
// where it is a clean tube (where its wall is farthest from every other vessel). Each zone
// is sampled on its own sparse grid: blocks of 32^3 voxels, only where a sphere of the zone
// (plus its clamp band) reaches, float values, contoured block by block (vtkFlyingEdges3D)
// and welded on the shared block faces. The parent zone keeps its side of the boundary
// plane, the child zone its side of a parallel plane one coarse voxel further, and a strip
// of triangles joins the two loops. The pieces are one oriented manifold; it is decimated
// (edges at most a twelfth of the local circumference), roughness-calibrated and checked
// like the patients.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <deque>
#include <limits>
#include <map>
#include <unordered_map>

#include <fmt/format.h>
#include <vtkCellArray.h>
#include <vtkCleanPolyData.h>
#include <vtkClipPolyData.h>
#include <vtkFlyingEdges3D.h>
#include <vtkFloatArray.h>
#include <vtkIdList.h>
#include <vtkImageData.h>
#include <vtkPointData.h>
#include <vtkPoints.h>
#include <vtkPolyData.h>
#include <vtkPolyDataConnectivityFilter.h>
#include <vtkTriangleFilter.h>

#include "pipeline/errors.hpp"
#include "pipeline/log.hpp"
#include "pipeline/units.hpp"
#include "preprocess/synth/artery.hpp"
#include "preprocess/synth/mesh_checks.hpp"
#include "preprocess/synth/simplify.hpp"
#include "preprocess/synth/synth_math.hpp"

namespace pulmo::synth {

namespace {

nlohmann::json json_of(const Vec3& v) { return {v.x(), v.y(), v.z()}; }
double deg(double radians) { return radians * 180.0 / pi; }

struct Capsule {
  Vec3 a, b;
  double radius;
};

// Distance between the segments [p1, q1] and [p2, q2] (Ericson, Real-Time Collision
// Detection, 5.1.9).
double segment_distance(const Vec3& p1, const Vec3& q1, const Vec3& p2, const Vec3& q2) {
  const Vec3 d1 = q1 - p1, d2 = q2 - p2, r = p1 - p2;
  const double a = d1.squaredNorm(), e = d2.squaredNorm(), f = d2.dot(r);
  const double eps = 1e-14;
  double s = 0, t = 0;
  if (a <= eps && e <= eps) return r.norm();
  if (a <= eps) {
    t = std::clamp(f / e, 0.0, 1.0);
  } else {
    const double c = d1.dot(r);
    if (e <= eps) {
      s = std::clamp(-c / a, 0.0, 1.0);
    } else {
      const double b = d1.dot(d2), denom = a * e - b * b;
      s = denom > eps ? std::clamp((b * f - c * e) / denom, 0.0, 1.0) : 0.0;
      t = (b * s + f) / e;
      if (t < 0) {
        t = 0;
        s = std::clamp(-c / a, 0.0, 1.0);
      } else if (t > 1) {
        t = 1;
        s = std::clamp((b - c) / a, 0.0, 1.0);
      }
    }
  }
  return ((p1 + s * d1) - (p2 + t * d2)).norm();
}

// Smallest wall-to-wall distance between two chains of capsules.
double capsule_clearance(const std::vector<Capsule>& a, const std::vector<Capsule>& b) {
  double c = std::numeric_limits<double>::infinity();
  for (const auto& x : a)
    for (const auto& y : b) c = std::min(c, segment_distance(x.a, x.b, y.a, y.b) - x.radius - y.radius);
  return c;
}

// A value of the lumen function with the local roughness amplitude (relative). `far`: the
// value is a clamp (the point lies at least a band away from every vessel it stands for),
// so it takes no part in a smooth union.
struct Eval {
  double value, scale;
  bool far;
};

// The smooth union of two subtrees: the patients' smooth_min, with the noise scales blended
// by the same weights. With a far value it is the plain minimum (a far value is a lower
// bound, at least a band, and the placement keeps non-adjacent vessels a blend radius +
// 0.5 mm apart: the true distance would not blend either), so clamped vessels never dent
// another's wall.
inline Eval tree_union(const Eval& a, const Eval& b, double k) {
  if (a.far || b.far) return a.value <= b.value ? a : b;
  const bool a_low = a.value <= b.value;
  const Eval& lo = a_low ? a : b;
  const Eval& hi = a_low ? b : a;
  if (k <= 0) return lo;
  const double h = std::max(k - (hi.value - lo.value), 0.0) / k;
  const double w = 0.5 * h;
  return {lo.value - h * h * k * 0.25, (1 - w) * lo.scale + w * hi.scale, false};
}

// A vessel's distance field is clamped at this distance from its wall [mm], beyond the
// smooth-union radii it takes part in (k): its own bifurcation's and its parent's.
double band_for(double k) { return std::max(2.0, 1.3 * k + 1.0); }
// A clamped value (also once stored as float) counts as far.
double far_from(double band) { return band * (1 - 1e-6); }

double spacing_of_level(double coarse, int level) { return coarse * std::pow(2.0, -0.5 * level); }
int level_of_spacing(double coarse, double wanted) {
  if (wanted >= coarse * (1 - 1e-9)) return 0;
  return static_cast<int>(std::ceil(2.0 * std::log2(coarse / wanted) - 1e-9));
}

constexpr int block_size = 32;  // voxels per block edge (33 samples)

struct MurrayFactors {
  double major, minor;
};
MurrayFactors murray_factors(double k) {
  const double major = 1.0 / std::cbrt(1.0 + k * k * k);
  return {major, k * major};
}

}  // namespace

// ---------------------------------------------------------------- split ratio, validation

TreeSplit tree_split(const ArteryShape& s) {
  const double r_first = 0.5 * std::min(s.rpa_diameter, s.lpa_diameter);
  const long steps = std::max(0L, s.generations - 1);
  auto narrowest = [&](double k) { return 2 * r_first * std::pow(murray_factors(k).minor, static_cast<double>(steps)); };
  double k = s.split_ratio;
  if (k <= 0) {  // the ratio whose narrowest outlet is outlet_diameter, within [0.3, 0.85]
    double lo = 0.3, hi = 0.85;
    if (steps == 0 || narrowest(lo) >= s.outlet_diameter) {
      k = lo;
    } else if (narrowest(hi) <= s.outlet_diameter) {
      k = hi;
    } else {
      for (int it = 0; it < 200; ++it) {
        const double mid = 0.5 * (lo + hi);
        (narrowest(mid) < s.outlet_diameter ? lo : hi) = mid;
      }
      k = 0.5 * (lo + hi);
    }
  }
  const auto f = murray_factors(k);
  return {k, f.major, f.minor, narrowest(k)};
}

namespace {

// A rough count of the triangles the zones' contours will have: 2.4 per voxel face of the
// wall, with each vessel at its own spacing (min(grid_spacing, r/4)), and 1.4 times that
// for the spacings' quantisation and the junctions (measured: 0.53 M for the default tree,
// 1.58 M for 7 generations).
double estimated_contour_triangles(const ArteryShape& s, const ArteryMeshing& m) {
  const auto split = tree_split(s);
  const double gs = m.grid_spacing;
  double total = 110000 * std::pow(0.5 / gs, 2);  // trunk, root, RPA and LPA (patient-a: 103k at 0.5 mm)
  std::vector<std::pair<double, long>> level{{0.5 * s.rpa_diameter, 1}, {0.5 * s.lpa_diameter, 1}};
  for (long g = 2; g <= s.generations; ++g) {
    std::vector<std::pair<double, long>> next;
    for (const auto& [r, n] : level)
      for (double f : {split.major_factor, split.minor_factor}) {
        const double rd = f * r, h = std::min(gs, rd / 4);
        const double area = 2 * pi * rd * (s.branch_length_ratio * rd + 1.5 * r);
        total += static_cast<double>(n) * 2.4 * area / (h * h);
        next.push_back({rd, n});
      }
    // merge equal radii (a binary tree has only g distinct radii per generation)
    std::sort(next.begin(), next.end());
    level.clear();
    for (const auto& e : next) {
      if (!level.empty() && std::abs(level.back().first - e.first) < 1e-12) level.back().second += e.second;
      else level.push_back(e);
    }
  }
  return 1.4 * total;
}

}  // namespace

void validate_tree(const ArteryShape& s, const ArteryMeshing& m) {
  if (s.split_ratio != 0 && (s.split_ratio < 0.2 || s.split_ratio > 1))
    throw InputError(fmt::format("artery/split_ratio = {} must be 0 (automatic) or lie in [0.2, 1]", s.split_ratio));
  if (s.outlet_diameter < min_tree_outlet_diameter)
    throw InputError(fmt::format("artery/outlet_diameter = {} mm is below the {} mm the tree generator "
                                 "resolves (its grid would need a {} mm spacing)",
                                 s.outlet_diameter, min_tree_outlet_diameter, min_tree_outlet_diameter / 8));
  const auto split = tree_split(s);
  if (split.narrowest_outlet < min_tree_outlet_diameter * (1 - 1e-9)) {
    if (s.split_ratio > 0)
      throw InputError(fmt::format(
          "artery/generations = {} with artery/split_ratio = {} makes the narrowest outlet {:.2f} mm across, "
          "below the {} mm minimum: lower artery/generations or raise artery/split_ratio",
          s.generations, s.split_ratio, split.narrowest_outlet, min_tree_outlet_diameter));
    throw InputError(fmt::format(
        "artery/generations = {} makes the narrowest outlet {:.2f} mm across even with the most even split "
        "the tree allows (split ratio 0.85), below the {} mm minimum: lower artery/generations",
        s.generations, split.narrowest_outlet, min_tree_outlet_diameter));
  }
  const double triangles = estimated_contour_triangles(s, m);
  // Measured: about 0.6 kB of peak memory per contour triangle (7 generations: 1.58 M, 0.93 GB).
  constexpr double limit = 6e6;
  if (triangles > limit)
    throw InputError(fmt::format(
        "artery/generations = {} with mesh/grid_spacing = {} mm needs about {:.1f} million contour triangles "
        "(about {:.0f} GB), more than the {:.0f} million the generator allows: lower artery/generations or raise "
        "mesh/grid_spacing", s.generations, m.grid_spacing, triangles / 1e6, triangles * 600 / 1e9, limit / 1e6));
}

// ---------------------------------------------------------------- the tree

struct ArteryModel::Tree {
  struct Branch {
    std::string name;        // "rpa", "lpa", then "<parent>_1" (major) and "<parent>_2" (minor)
    int parent = -1;         // -1: the trunk
    int generation = 1;      // the RPA and LPA are generation 1
    int major = -1, minor = -1;
    double radius = 0;       // past the taper [mm]
    double length = 0;       // bifurcation point to its outlet or to its own bifurcation [mm]
    double extension = 0;    // the tube goes on past its outlet by this much [mm]
    double arc = 0;          // arclength of the initial turn
    double angle = 0;        // from the parent's end tangent [rad]
    double phi_deg = 0;      // rotation of the plane of its daughters (placement)
    double length_scale = 1; // fraction of the visible length kept by the placement (daughters)
    Curve curve;
    std::vector<Sphere> spheres;
    std::vector<double> sphere_s;  // arclength of each sphere
    std::vector<Capsule> capsules;  // past its first parent radius (the part outside the junction)
    Vec3 plane_normal = Vec3::Zero();  // normal of the bifurcation plane it left from
    Vec3 centre = Vec3::Zero();        // bounding sphere of the capsules
    double reach = 0;
    double blend_bif = 0, blend_carina = 0;  // its own bifurcation's smooth-union radii
    double band = 2;         // its distance field is clamped here [mm]
    double noise = 1;        // roughness amplitude relative to mesh/surface_noise
    Vec3 lo = Vec3::Zero(), hi = Vec3::Zero();  // spheres' box inflated by radius + band
    bool outlet() const { return major < 0; }
    bool contains(const Vec3& x) const {
      return (x.array() >= lo.array()).all() && (x.array() <= hi.array()).all();
    }
  };
  struct Zone {
    int level = 0;
    double spacing = 0;
    int root = -1;                // the vessel it begins on; -1: the root zone (trunk, sinuses, inlet)
    std::vector<int> members;     // vessels in this zone (the root from its second plane on)
    std::vector<int> boundary;    // daughters of members that begin another zone (up to their plane)
  };

  std::vector<Branch> branches;  // [0] RPA, [1] LPA, then breadth first
  TreeSplit split{};
  double angle_major = 0, angle_minor = 0;
  double r_trunk = 13.5, r_first = 8.5, blend_radius = 4;
  double root_bif = 4, root_carina = 3, sinus_blend = 2.5, root_band = 6.2;
  Vec3 root_lo = Vec3::Zero(), root_hi = Vec3::Zero();
  std::vector<Capsule> trunk_capsules;
  std::vector<Eval> absent;  // each vessel's subtree value where none of it is near
  double min_clearance = std::numeric_limits<double>::infinity();

  // The smooth-union radius of a bifurcation: the pulmonary one's (blend_radius), scaled by
  // the minor daughter's radius relative to the narrower of the RPA and LPA.
  double blend_of(int node) const {
    if (node < 0) return root_bif;
    const auto& b = branches[static_cast<size_t>(node)];
    return b.minor < 0 ? 0.0 : blend_radius * branches[static_cast<size_t>(b.minor)].radius / r_first;
  }
  const Branch& at(int b) const { return branches[static_cast<size_t>(b)]; }
  Branch& at(int b) { return branches[static_cast<size_t>(b)]; }
  int lowest_common_ancestor(int a, int b) const {
    std::vector<int> up;
    for (int x = a; x >= 0; x = at(x).parent) up.push_back(x);
    for (int y = b; y >= 0; y = at(y).parent)
      if (std::find(up.begin(), up.end(), y) != up.end()) return y;
    return -1;
  }
  long outlets() const {
    long n = 0;
    for (const auto& b : branches) n += b.outlet();
    return n;
  }
};

namespace {

// Spheres along a centreline (the rule of ArteryModel::spheres_along) with their arclengths.
template <class Curve, class Sphere>
void spheres_with_arclength(const Curve& c, std::vector<Sphere>& out, std::vector<double>& s) {
  double next = c.arclength.front();
  for (size_t i = 0; i < c.points.size(); ++i) {
    if (c.arclength[i] + 1e-9 < next && i + 1 != c.points.size()) continue;
    out.push_back({c.points[i], c.radius[i]});
    s.push_back(c.arclength[i]);
    next = c.arclength[i] + std::min(0.5, 0.04 * c.radius[i]);
  }
}

// Capsules covering a sampled centreline: pieces of about max(r, 1 mm), each as wide as
// the widest sample it covers.
template <class Curve>
std::vector<Capsule> capsules_of(const Curve& c, double extra_radius_until = -1e30, double extra = 0,
                                 double from = -1e30) {
  std::vector<Capsule> out;
  size_t i = 0;
  while (i + 1 < c.points.size() && c.arclength[i + 1] <= from) ++i;
  while (i + 1 < c.points.size()) {
    size_t j = i + 1;
    double r = std::max(c.radius[i], c.radius[j]);
    while (j + 1 < c.points.size() && (c.points[j] - c.points[i]).norm() < std::max(1.0, 0.8 * r)) {
      ++j;
      r = std::max(r, c.radius[j]);
    }
    double widen = 0;
    for (size_t q = i; q <= j; ++q)
      if (c.arclength[q] <= extra_radius_until) widen = extra;
    out.push_back({c.points[i], c.points[j], r + widen});
    i = j;
  }
  return out;
}

double radius_at(const std::vector<double>& arclength, const std::vector<double>& radius, double s) {
  const auto it = std::lower_bound(arclength.begin(), arclength.end(), s);
  if (it == arclength.begin()) return radius.front();
  if (it == arclength.end()) return radius.back();
  const size_t i = static_cast<size_t>(it - arclength.begin());
  const double w = (s - arclength[i - 1]) / (arclength[i] - arclength[i - 1]);
  return (1 - w) * radius[i - 1] + w * radius[i];
}

}  // namespace

void ArteryModel::build_tree() {
  auto tree = std::make_shared<Tree>();
  Tree& T = *tree;
  const auto& s = shape_;
  const Blends k = blends_of(s);
  T.r_trunk = 0.5 * s.trunk_diameter;
  T.blend_radius = s.blend_radius;
  T.r_first = 0.5 * std::min(s.rpa_diameter, s.lpa_diameter);
  T.root_bif = k.bifurcation;
  T.root_carina = k.carina;
  T.sinus_blend = k.sinus;
  T.root_band = band_for(std::max(k.bifurcation, k.sinus));
  T.split = tree_split(s);
  {
    const double M = T.split.major_factor, m = T.split.minor_factor;
    T.angle_major = std::acos(std::clamp((1 + std::pow(M, 4) - std::pow(m, 4)) / (2 * M * M), -1.0, 1.0));
    T.angle_minor = std::acos(std::clamp((1 + std::pow(m, 4) - std::pow(M, 4)) / (2 * m * m), -1.0, 1.0));
  }
  // The trunk as an obstacle: its sinus segment is as wide as the bulges.
  T.trunk_capsules = capsules_of(trunk_, annulus_z() + s.sinus_height, s.sinus_bulge);

  // The RPA and LPA exactly as for the patients (build_branches), without extensions.
  const Vec3 t0 = trunk_.tangents.back();
  const Vec3 n0 = t0.cross(bifurcation_plane_e_).normalized();
  const double total = rad(s.bifurcation_angle_deg);
  auto first = [&](const char* name, const Curve& c, double diameter, double length, double angle) {
    Tree::Branch b;
    b.name = name;
    b.radius = 0.5 * diameter;
    b.length = length;
    b.angle = angle;
    b.arc = angle * 1.2 * b.radius;
    b.curve = c;
    spheres_with_arclength(c, b.spheres, b.sphere_s);
    b.capsules = capsules_of(c);
    b.plane_normal = n0;
    T.branches.push_back(std::move(b));
  };
  first("rpa", rpa_, s.rpa_diameter, s.rpa_length, s.rpa_angle_share * total);
  first("lpa", lpa_, s.lpa_diameter, s.lpa_length, (1 - s.rpa_angle_share) * total);

  auto bounding = [](Tree::Branch& b) {
    Vec3 c = Vec3::Zero();
    for (const auto& cap : b.capsules) c += 0.5 * (cap.a + cap.b);
    c /= static_cast<double>(std::max<size_t>(1, b.capsules.size()));
    double r = 0;
    for (const auto& cap : b.capsules) r = std::max({r, (cap.a - c).norm() + cap.radius, (cap.b - c).norm() + cap.radius});
    b.centre = c;
    b.reach = r;
  };
  for (auto& b : T.branches) bounding(b);

  // A daughter of `parent` (see the file comment for the shape).
  auto daughter = [&](int parent, double r, double angle, const Vec3& w, double length, double extension) {
    const auto& P = T.at(parent);
    Tree::Branch d;
    d.parent = parent;
    d.generation = P.generation + 1;
    d.radius = r;
    d.length = length;
    d.extension = extension;
    d.angle = angle;
    const Vec3 b = P.curve.points.back(), t = P.curve.tangents.back();
    const double r_p = P.radius, r_start = std::max(r, 0.8 * r_p), turn = 1.2 * r;
    d.arc = angle * turn;
    const Vec3 dir = std::cos(angle) * t + std::sin(angle) * w;
    const Vec3 arc_end = b + turn * (std::sin(angle) * t + (1 - std::cos(angle)) * w);
    const double ds = std::min(0.25, 0.1 * r), s0 = -0.5 * r_p, s1 = length + extension;
    const long n = static_cast<long>(std::ceil((s1 - s0) / ds - 1e-9));
    for (long i = 0; i <= n; ++i) {
      const double sl = std::min(s0 + static_cast<double>(i) * ds, s1);
      Vec3 p, tan;
      if (sl <= 0) {
        p = b + sl * t, tan = t;
      } else if (sl <= d.arc) {
        const double a = sl / turn;
        p = b + turn * (std::sin(a) * t + (1 - std::cos(a)) * w);
        tan = std::cos(a) * t + std::sin(a) * w;
      } else {
        p = arc_end + (sl - d.arc) * dir, tan = dir;
      }
      d.curve.points.push_back(p);
      d.curve.tangents.push_back(tan);
      d.curve.arclength.push_back(sl);
      d.curve.radius.push_back(r_start + (r - r_start) * smoothstep(0, 0.4 * length, sl));
    }
    spheres_with_arclength(d.curve, d.spheres, d.sphere_s);
    d.capsules = capsules_of(d.curve, -1e30, 0, r_p);
    bounding(d);
    return d;
  };

  // Clearance of a new vessel (a daughter of `parent`, not yet in the list) from every
  // placed vessel but its parent, less the margin of their nearest common ancestor.
  auto clearance_of = [&](const std::vector<Capsule>& caps, const Vec3& centre, double reach, int parent) {
    double worst = std::numeric_limits<double>::infinity();
    for (size_t x = 0; x < T.branches.size(); ++x) {
      if (static_cast<int>(x) == parent) continue;
      const auto& X = T.branches[x];
      const double margin = T.blend_of(T.lowest_common_ancestor(parent, static_cast<int>(x))) + 0.5;
      if ((X.centre - centre).norm() - X.reach - reach - margin > worst) continue;
      worst = std::min(worst, capsule_clearance(caps, X.capsules) - margin);
    }
    worst = std::min(worst, capsule_clearance(caps, T.trunk_capsules) - (T.root_bif + 0.5));
    return worst;
  };

  const double c_len = s.branch_length_ratio;
  std::deque<int> queue{0, 1};
  while (!queue.empty()) {
    const int p = queue.front();
    queue.pop_front();
    if (T.at(p).generation >= s.generations) continue;
    const Vec3 t = T.at(p).curve.tangents.back();
    Vec3 w0 = T.at(p).plane_normal - T.at(p).plane_normal.dot(t) * t;
    if (w0.norm() < 1e-9) w0 = t.unitOrthogonal();
    w0.normalize();
    const Vec3 w1 = t.cross(w0);
    const double r_p = T.at(p).radius;
    const double r_M = T.split.major_factor * r_p, r_m = T.split.minor_factor * r_p;
    const bool leaves = T.at(p).generation + 1 >= s.generations;
    bool placed = false;
    Tree::Branch best_M, best_m;
    double best_score = -std::numeric_limits<double>::infinity();
    Vec3 best_w = w0;
    for (double scale : {1.0, 0.8, 0.6, 0.45}) {
      for (int j : {0, 1, -1, 2, -2, 3, -3, 4, -4, 5, -5, 6}) {
        const double phi = rad(30.0 * j);
        const Vec3 w = std::cos(phi) * w0 + std::sin(phi) * w1;
        auto M = daughter(p, r_M, T.angle_major, w, scale * c_len * r_M + 1.5 * r_p, leaves ? 2 * r_M : 0);
        auto m = daughter(p, r_m, T.angle_minor, -w, scale * c_len * r_m + 1.5 * r_p, leaves ? 2 * r_m : 0);
        const double tubes = std::min(clearance_of(M.capsules, M.centre, M.reach, p),
                                      clearance_of(m.capsules, m.centre, m.reach, p));
        if (tubes < 0) continue;
        // Room ahead: a probe as long as the daughter's own major daughter will be.
        double ahead = tubes;
        if (!leaves)
          for (const auto* d : {&M, &m}) {
            const Vec3 e = d->curve.points.back(), dt = d->curve.tangents.back();
            const double len = c_len * d->radius + 1.5 * d->radius;
            const std::vector<Capsule> probe{{e, e + len * dt, T.split.major_factor * d->radius}};
            ahead = std::min(ahead, clearance_of(probe, e + 0.5 * len * dt, 0.5 * len + d->radius, p));
          }
        if (ahead > best_score + 1e-9) {
          best_score = ahead;
          best_M = std::move(M);
          best_m = std::move(m);
          best_w = w;
          best_M.phi_deg = best_m.phi_deg = 30.0 * j;
          best_M.length_scale = best_m.length_scale = scale;
          placed = true;
        }
      }
      if (placed) break;
    }
    if (!placed)
      throw InputError(fmt::format(
          "the tree does not fit: no rotation or shortening of the daughters of '{}' keeps them clear of the "
          "other vessels; lower artery/generations or artery/branch_length_ratio", T.at(p).name));
    const Vec3 plane = t.cross(best_w).normalized();
    best_M.plane_normal = best_m.plane_normal = plane;
    best_M.name = T.at(p).name + "_1";
    best_m.name = T.at(p).name + "_2";
    T.min_clearance = std::min(T.min_clearance, std::min(clearance_of(best_M.capsules, best_M.centre, best_M.reach, p),
                                                         clearance_of(best_m.capsules, best_m.centre, best_m.reach, p)));
    const int iM = static_cast<int>(T.branches.size());
    T.at(p).major = iM;
    T.at(p).minor = iM + 1;
    T.branches.push_back(std::move(best_M));
    T.branches.push_back(std::move(best_m));
    queue.push_back(iM);
    queue.push_back(iM + 1);
  }

  // Blends, clamp bands, noise scales, boxes, far-field values.
  for (size_t i = 0; i < T.branches.size(); ++i) {
    auto& b = T.branches[i];
    b.blend_bif = b.outlet() ? 0.0 : T.blend_of(static_cast<int>(i));
    b.blend_carina = 0.75 * b.blend_bif;
    b.band = band_for(std::max(b.blend_bif, T.blend_of(b.parent)));
    b.noise = std::min(1.0, b.radius / 4.0);
    b.lo = Vec3::Constant(1e30), b.hi = Vec3::Constant(-1e30);
    for (const auto& sp : b.spheres) {
      b.lo = b.lo.cwiseMin(sp.centre - Vec3::Constant(sp.radius + b.band));
      b.hi = b.hi.cwiseMax(sp.centre + Vec3::Constant(sp.radius + b.band));
    }
  }
  T.root_lo = Vec3::Constant(1e30), T.root_hi = Vec3::Constant(-1e30);
  for (const auto* group : {&trunk_spheres_, &sinus_spheres_})
    for (const auto& sp : *group) {
      T.root_lo = T.root_lo.cwiseMin(sp.centre - Vec3::Constant(sp.radius + T.root_band));
      T.root_hi = T.root_hi.cwiseMax(sp.centre + Vec3::Constant(sp.radius + T.root_band));
    }
  T.absent.assign(T.branches.size(), Eval{0, 1, true});
  for (size_t i = T.branches.size(); i-- > 0;) {
    const auto& b = T.branches[i];
    const Eval tube{b.band, b.noise, true};
    T.absent[i] = b.outlet() ? tube
                             : tree_union(tube, tree_union(T.absent[static_cast<size_t>(b.major)],
                                                           T.absent[static_cast<size_t>(b.minor)], b.blend_carina),
                                          b.blend_bif);
  }

  tree_ = tree;  // the lumen function is complete from here on
}

// ---------------------------------------------------------------- lumen function

double ArteryModel::tree_lumen(const Vec3& x, double* noise_scale) const {
  const Tree& T = *tree_;
  thread_local std::vector<Eval> F;
  F.resize(T.branches.size());
  for (size_t i = T.branches.size(); i-- > 0;) {
    const auto& b = T.branches[i];
    double tube = b.band;
    if (b.contains(x))
      for (const auto& sp : b.spheres) tube = std::min(tube, (x - sp.centre).norm() - sp.radius);
    const Eval e{tube, b.noise, tube >= far_from(b.band)};
    F[i] = b.outlet() ? e
                      : tree_union(e, tree_union(F[static_cast<size_t>(b.major)], F[static_cast<size_t>(b.minor)],
                                                 b.blend_carina),
                                   b.blend_bif);
  }
  double trunk = T.root_band, sinus = T.root_band;
  if ((x.array() >= T.root_lo.array()).all() && (x.array() <= T.root_hi.array()).all()) {
    for (const auto& sp : trunk_spheres_) trunk = std::min(trunk, (x - sp.centre).norm() - sp.radius);
    for (const auto& sp : sinus_spheres_)
      if (((x - sp.centre).cwiseAbs().array() <= sp.radius + T.root_band).all())
        sinus = smooth_min(sinus, (x - sp.centre).norm() - sp.radius, 2.0);
  }
  const Eval root{smooth_min(trunk, sinus, T.sinus_blend), 1.0,
                  trunk >= far_from(T.root_band) && sinus >= T.root_band - 1.0};
  const Eval all = tree_union(root, tree_union(F[0], F[1], T.root_carina), T.root_bif);
  if (noise_scale) *noise_scale = all.scale;
  return all.value;
}

namespace {

struct Nearest {
  int node = -1;  // -1: the root (trunk, sinuses)
  double distance = std::numeric_limits<double>::infinity();
  double radius = 0;  // of the nearest sphere
};

}  // namespace

// ---------------------------------------------------------------- boundaries and truth

std::vector<OpenBoundary> ArteryModel::tree_boundaries() const {
  std::vector<OpenBoundary> out;
  out.push_back({"inlet", to_patient(Vec3::Zero()), dir_to_patient(-Vec3::UnitZ()), shape_.rvot_diameter});
  for (const auto& b : tree_->branches)
    if (b.outlet())
      out.push_back({"outlet_" + b.name, to_patient(b.curve.at(b.length)), dir_to_patient(b.curve.tangent_at(b.length)),
                     2 * b.radius});
  return out;
}

void ArteryModel::add_tree_truth(nlohmann::json& j) const {
  const Tree& T = *tree_;
  nlohmann::json branches = nlohmann::json::array(), bifurcations = nlohmann::json::array();
  double narrowest = 1e30, widest = 0;
  for (const auto& b : T.branches) {
    nlohmann::json e = {{"name", b.name},
                        {"parent", b.parent < 0 ? std::string("trunk") : T.at(b.parent).name},
                        {"generation", b.generation},
                        {"radius", b.radius},
                        {"diameter", 2 * b.radius},
                        {"length", b.length},
                        {"start", json_of(to_patient(b.curve.at(0)))},
                        {"end", json_of(to_patient(b.curve.at(b.length)))},
                        {"end_tangent", json_of(dir_to_patient(b.curve.tangent_at(b.length)))},
                        {"angle_from_parent_deg", deg(b.angle)},
                        {"outlet", b.outlet()}};
    if (!b.outlet()) e["daughters"] = {T.at(b.major).name, T.at(b.minor).name};
    if (b.generation > 1) e["length_scale"] = b.length_scale;
    branches.push_back(e);
    if (b.outlet()) narrowest = std::min(narrowest, 2 * b.radius), widest = std::max(widest, 2 * b.radius);
    if (!b.outlet()) {
      const double rp = b.radius, rM = T.at(b.major).radius, rm = T.at(b.minor).radius;
      bifurcations.push_back({{"parent", b.name},
                              {"major", T.at(b.major).name},
                              {"minor", T.at(b.minor).name},
                              {"point", json_of(to_patient(b.curve.at(b.length)))},
                              {"r_parent", rp},
                              {"r_major", rM},
                              {"r_minor", rm},
                              {"ratio", rm / rM},
                              {"murray_residual", (rp * rp * rp - rM * rM * rM - rm * rm * rm) / (rp * rp * rp)},
                              {"angle_major_deg", deg(T.at(b.major).angle)},
                              {"angle_minor_deg", deg(T.at(b.minor).angle)},
                              {"plane_rotation_deg", T.at(b.major).phi_deg}});
    }
  }
  j["tree"] = {
      {"generations", shape_.generations},
      {"outlets", T.outlets()},
      {"vessels", T.branches.size()},
      {"split_ratio", T.split.ratio},
      {"split_ratio_meaning", "r_minor / r_major at every bifurcation below the RPA and LPA"},
      {"major_factor", T.split.major_factor},
      {"minor_factor", T.split.minor_factor},
      {"murray_law", "r_parent^3 = r_major^3 + r_minor^3 at every bifurcation listed (the pulmonary "
                     "bifurcation, trunk to RPA and LPA, keeps the preset's diameters, as for the patients)"},
      {"angle_major_deg", deg(T.angle_major)},
      {"angle_minor_deg", deg(T.angle_minor)},
      {"angle_rule", "Murray's optimal angles: cos a = (r_p^4 + r_d^4 - r_o^4) / (2 r_p^2 r_d^2)"},
      {"branch_length_ratio", shape_.branch_length_ratio},
      {"length_rule", "a daughter is length_scale * branch_length_ratio * r + 1.5 r_parent long (centreline, "
                      "from its parent's end)"},
      {"narrowest_outlet_diameter", narrowest},
      {"widest_outlet_diameter", widest},
      {"min_clearance_mm", T.min_clearance},
      {"clearance_meaning", "smallest wall-to-wall distance between non-adjacent vessels, less the margin "
                            "(the smooth-union radius of their nearest common ancestor + 0.5 mm)"},
      {"branches", branches},
      {"bifurcations", bifurcations}};
}

// ---------------------------------------------------------------- zones

namespace {

// Where a vessel may carry a zone boundary: the arclength whose neighbourhood (from 1.2 r
// before to gap + 1.2 r after) is farthest from every other vessel, with the clearance
// there (wall to distance field, less the required blend radius and voxel).
struct InterfaceChoice {
  double s = -1, clearance = -1e30;
};

}  // namespace

namespace {
// Loops of boundary edges, each ordered along its triangles' edge direction.
std::vector<std::vector<vtkIdType>> directed_boundary_loops(vtkPolyData* surface) {
  std::map<std::pair<vtkIdType, vtkIdType>, int> uses;
  auto ids = vtkSmartPointer<vtkIdList>::New();
  auto* polys = surface->GetPolys();
  polys->InitTraversal();
  std::vector<std::pair<vtkIdType, vtkIdType>> directed;
  while (polys->GetNextCell(ids)) {
    for (vtkIdType e = 0; e < 3; ++e) {
      const vtkIdType a = ids->GetId(e), b = ids->GetId((e + 1) % 3);
      ++uses[{std::min(a, b), std::max(a, b)}];
      directed.push_back({a, b});
    }
  }
  std::map<vtkIdType, vtkIdType> next;
  for (const auto& [a, b] : directed)
    if (uses[{std::min(a, b), std::max(a, b)}] == 1) next[a] = b;
  std::vector<std::vector<vtkIdType>> loops;
  std::map<vtkIdType, bool> seen;
  for (const auto& [start, unused] : next) {
    (void)unused;
    if (seen[start]) continue;
    std::vector<vtkIdType> loop;
    vtkIdType v = start;
    while (!seen[v]) {
      seen[v] = true;
      loop.push_back(v);
      const auto it = next.find(v);
      if (it == next.end()) break;
      v = it->second;
    }
    loops.push_back(loop);
  }
  return loops;
}

Vec3 point_of(vtkPolyData* s, vtkIdType i) {
  double p[3];
  s->GetPoint(i, p);
  return {p[0], p[1], p[2]};
}

}  // namespace

// ---------------------------------------------------------------- surface

vtkSmartPointer<vtkPolyData> ArteryModel::build_tree_surface(const ArteryMeshing& m) const {
  const Tree& T = *tree_;
  const double gs = m.grid_spacing;
  const size_t nb = T.branches.size();

  // Zones: each vessel's level (its spacing), and where a zone begins on it, the arclength
  // of the first boundary plane and the gap to the second.
  std::vector<int> level(nb);
  std::vector<double> iface(nb, -1), gap(nb, 0);
  int root_level = 0;
  {
    double root_need = gs;
    for (int c : {0, 1}) root_need = std::min(root_need, T.at(c).radius / 2.5);
    root_level = level_of_spacing(gs, root_need);
  }
  for (size_t i = 0; i < nb; ++i) {
    const auto& b = T.branches[i];
    double need = std::min(gs, b.radius / 4);
    if (!b.outlet()) need = std::min({need, T.at(b.major).radius / 2.5, T.at(b.minor).radius / 2.5});
    level[i] = level_of_spacing(gs, need);
  }
  auto level_of_node = [&](int node) { return node < 0 ? root_level : level[static_cast<size_t>(node)]; };

  // Clearance of vessel b's wall (eight points around it) at arclength s from every other
  // vessel's spheres: how far the nearest other vessel's distance field is from 0 there.
  auto wall_clearance = [&](int bi, double sl) {
    const auto& b = T.at(bi);
    const Vec3 p = b.curve.at(sl), t = b.curve.tangent_at(sl), u = t.unitOrthogonal(), v = t.cross(u);
    const double r = radius_at(b.curve.arclength, b.curve.radius, sl);
    std::array<Vec3, 8> wall;
    for (int q = 0; q < 8; ++q) wall[static_cast<size_t>(q)] = p + r * (std::cos(q * pi / 4) * u + std::sin(q * pi / 4) * v);
    double c = std::numeric_limits<double>::infinity();
    auto against = [&](const std::vector<Sphere>& spheres) {
      for (const auto& sp : spheres)
        for (const auto& q : wall) c = std::min(c, (q - sp.centre).norm() - sp.radius);
    };
    for (size_t o = 0; o < nb; ++o) {
      if (static_cast<int>(o) == bi) continue;
      const auto& other = T.branches[o];
      if (((p.array() < other.lo.array() - r).any() || (p.array() > other.hi.array() + r).any())) continue;
      against(other.spheres);
    }
    if (!((p.array() < T.root_lo.array() - r).any() || (p.array() > T.root_hi.array() + r).any())) {
      against(trunk_spheres_);
      against(sinus_spheres_);
    }
    return c;
  };
  // The boundary plane goes where the truncated tube pieces of both zones (1.2 r before the
  // first plane to 1.2 r past the second) stay clear of every other vessel by the largest
  // smooth-union radius involved plus two coarse voxels.
  auto choose_interface = [&](int bi, double coarse) {
    const auto& b = T.at(bi);
    const double r = b.radius, delta = coarse;
    const double required = std::max(b.blend_bif, T.blend_of(b.parent)) + 0.5 * coarse;
    const double lo_s = std::max(b.arc, 0.0) + 1.3 * r;
    const double hi_s = b.outlet() ? b.length - delta - 2.2 * r : b.length - delta - 1.3 * r;
    InterfaceChoice best;
    if (hi_s <= lo_s) return best;
    const double mid = 0.5 * (lo_s + hi_s);
    for (double sl = lo_s; sl <= hi_s + 1e-9; sl += 0.25 * r) {
      double c = std::numeric_limits<double>::infinity();
      for (double w = sl - 1.2 * r; w <= sl + delta + 1.2 * r + 1e-9; w += 0.4 * r) c = std::min(c, wall_clearance(bi, w));
      c -= required;
      const bool better = c > best.clearance + 1e-9 ||
                          (std::abs(c - best.clearance) <= 1e-9 && std::abs(sl - mid) < std::abs(best.s - mid));
      if (better) best = {sl, c};
    }
    return best;
  };

  // Levels: a vessel that begins a zone needs a clean stretch of tube for the boundary;
  // where none exists it joins its parent's zone (the finer of the two levels).
  for (int round = 0; round < 200; ++round) {
    bool changed = false;
    for (size_t i = 0; i < nb && !changed; ++i) {
      const int parent_level = level_of_node(T.branches[i].parent);
      if (level[i] == parent_level) continue;
      const double coarse = std::max(spacing_of_level(gs, parent_level), spacing_of_level(gs, level[i]));
      const auto choice = choose_interface(static_cast<int>(i), coarse);
      log::verbose("zone boundary on {} (r {:.2f} mm, length {:.2f} mm, level {} -> {}): best at s = {:.2f} mm, "
                   "clearance {:.2f} mm beyond the required", T.branches[i].name, T.branches[i].radius,
                   T.branches[i].length, parent_level, level[i], choice.s, choice.clearance);
      if (choice.s > 0 && choice.clearance >= 0) {
        iface[i] = choice.s;
        gap[i] = coarse;
        continue;
      }
      if (level[i] > parent_level) {
        if (T.branches[i].parent < 0) root_level = level[i];
        else level[static_cast<size_t>(T.branches[i].parent)] = level[i];
      } else {
        level[i] = parent_level;
      }
      changed = true;
    }
    if (!changed) break;
  }
  // Zones.
  std::vector<Tree::Zone> zones(1);
  zones[0].level = root_level;
  zones[0].spacing = spacing_of_level(gs, root_level);
  std::vector<int> zone_of(nb, 0);
  for (size_t i = 0; i < nb; ++i) {
    const auto& b = T.branches[i];
    const int pz = b.parent < 0 ? 0 : zone_of[static_cast<size_t>(b.parent)];
    if (level[i] == level_of_node(b.parent)) {
      zone_of[i] = pz;
      iface[i] = -1;
    } else {
      Tree::Zone z;
      z.level = level[i];
      z.spacing = spacing_of_level(gs, level[i]);
      z.root = static_cast<int>(i);
      zone_of[i] = static_cast<int>(zones.size());
      zones[static_cast<size_t>(pz)].boundary.push_back(static_cast<int>(i));
      zones.push_back(z);
    }
    zones[static_cast<size_t>(zone_of[i])].members.push_back(static_cast<int>(i));
  }
  double finest = gs;
  for (const auto& z : zones) finest = std::min(finest, z.spacing);
  log::info("tree: {} generations, {} vessels, {} outlets, split ratio {:.3f} (r_minor / r_major; major {:.3f}, "
            "minor {:.3f} of the parent, angles {:.1f} and {:.1f} deg), narrowest outlet {:.2f} mm",
            shape_.generations, nb, T.outlets(), T.split.ratio, T.split.major_factor, T.split.minor_factor,
            deg(T.angle_major), deg(T.angle_minor), T.split.narrowest_outlet);
  log::info("grid: {} zones, spacing {} mm (mesh/grid_spacing) down to {:.3f} mm (r / 4 of the narrowest vessels); "
            "about {:.2f} million contour triangles expected", zones.size(), gs, finest,
            estimated_contour_triangles(shape_, m) / 1e6);

  // Nearest vessel (untruncated): who owns a point near a cut plane, and the local radius.
  auto nearest = [&](const Vec3& x) {
    Nearest best;
    for (size_t i = 0; i < nb; ++i) {
      const auto& b = T.branches[i];
      if (!b.contains(x)) continue;
      for (const auto& sp : b.spheres) {
        const double d = (x - sp.centre).norm() - sp.radius;
        if (d < best.distance) best = {static_cast<int>(i), d, sp.radius};
      }
    }
    if ((x.array() >= T.root_lo.array()).all() && (x.array() <= T.root_hi.array()).all())
      for (const auto* group : {&trunk_spheres_, &sinus_spheres_})
        for (const auto& sp : *group) {
          const double d = (x - sp.centre).norm() - sp.radius;
          if (d < best.distance) best = {-1, d, sp.radius};
        }
    return best;
  };

  const ValueNoise roughness(noise_length, m.seed);
  const double noise = m.surface_noise;

  struct Tube {
    int node;  // vessel; -1 trunk, -2 sinuses
    size_t first, last;
    double band;
  };
  struct Plane {
    int owner;
    Vec3 centre, keep;  // keep: unit normal into the kept half
    double ball;
  };
  std::vector<vtkSmartPointer<vtkPolyData>> pieces(zones.size());
  long total_voxels = 0, total_blocks = 0, contour_triangles = 0;

  for (size_t zi = 0; zi < zones.size(); ++zi) {
    const auto& Z = zones[zi];
    const double h = Z.spacing;
    // The zone's tubes, truncated at its boundary planes.
    std::vector<Tube> tubes;
    std::vector<Plane> planes;
    if (Z.root < 0) {
      tubes.push_back({-1, 0, trunk_spheres_.size(), T.root_band});
      tubes.push_back({-2, 0, sinus_spheres_.size(), T.root_band});
    }
    auto sphere_range = [&](int bi, double from, double to) {
      const auto& ss = T.at(bi).sphere_s;
      const size_t first = static_cast<size_t>(std::lower_bound(ss.begin(), ss.end(), from) - ss.begin());
      const size_t last = static_cast<size_t>(std::upper_bound(ss.begin(), ss.end(), to) - ss.begin());
      return std::pair<size_t, size_t>{first, last};
    };
    for (int bi : Z.members) {
      const auto& b = T.at(bi);
      double from = -1e30;
      if (bi == Z.root) {
        const double m_c = std::max(b.radius, 3 * h);
        from = iface[static_cast<size_t>(bi)] + gap[static_cast<size_t>(bi)] - m_c;
        const double sp = iface[static_cast<size_t>(bi)] + gap[static_cast<size_t>(bi)];
        planes.push_back({bi, b.curve.at(sp), b.curve.tangent_at(sp), 3.5 * b.radius});
      }
      const auto [f, l] = sphere_range(bi, from, 1e30);
      tubes.push_back({bi, f, l, b.band});
      if (b.outlet())
        planes.push_back({bi, b.curve.at(b.length), -b.curve.tangent_at(b.length), b.extension + 2 * b.radius});
    }
    for (int ci : Z.boundary) {
      const auto& c = T.at(ci);
      const double m_p = std::max(c.radius, 3 * h);
      const auto [f, l] = sphere_range(ci, -1e30, iface[static_cast<size_t>(ci)] + m_p);
      tubes.push_back({ci, f, l, c.band});
      const double sp = iface[static_cast<size_t>(ci)];
      planes.push_back({ci, c.curve.at(sp), -c.curve.tangent_at(sp), 3.5 * c.radius});
    }
    auto spheres_of = [&](int node) -> const std::vector<Sphere>& {
      if (node == -1) return trunk_spheres_;
      if (node == -2) return sinus_spheres_;
      return T.at(node).spheres;
    };

    // The sparse grid: blocks reached by a sphere plus its band.
    Vec3 lo = Vec3::Constant(1e30);
    for (const auto& tube : tubes)
      for (size_t q = tube.first; q < tube.last; ++q) {
        const auto& sp = spheres_of(tube.node)[q];
        lo = lo.cwiseMin(sp.centre - Vec3::Constant(sp.radius + tube.band + 2 * h));
      }
    lo -= Vec3(0.37, 0.29, 0.41) * h;  // no cut plane along grid lines (as for the patients)
    // The inlet plane z = 0 is a grid direction: put it half way between two grid planes.
    {
      const double q = -lo.z() / h, frac = q - std::floor(q);
      lo.z() -= (0.5 - frac) * h;
    }
    auto pack = [](long i, long j, long k) { return i | (j << 21) | (k << 42); };
    std::map<long, std::vector<std::pair<size_t, size_t>>> blocks;  // key -> (tube, sphere)
    long hi_index[3] = {0, 0, 0};
    for (size_t ti = 0; ti < tubes.size(); ++ti)
      for (size_t q = tubes[ti].first; q < tubes[ti].last; ++q) {
        const auto& sp = spheres_of(tubes[ti].node)[q];
        long b0[3], b1[3];
        for (int a = 0; a < 3; ++a) {
          const long i0 = std::max(0L, static_cast<long>(std::floor((sp.centre[a] - sp.radius - tubes[ti].band - lo[a]) / h)));
          const long i1 = static_cast<long>(std::ceil((sp.centre[a] + sp.radius + tubes[ti].band - lo[a]) / h));
          hi_index[a] = std::max(hi_index[a], i1);
          // a sample on a block face belongs to both blocks
          b0[a] = std::max(0L, (i0 - 1) / block_size);
          b1[a] = i1 / block_size;
        }
        for (long k = b0[2]; k <= b1[2]; ++k)
          for (long j = b0[1]; j <= b1[1]; ++j)
            for (long i = b0[0]; i <= b1[0]; ++i) blocks[pack(i, j, k)].push_back({ti, q});
      }
    if (hi_index[0] >= (1L << 21) * block_size || hi_index[1] >= (1L << 21) * block_size)
      throw InternalError("tree grid: too many blocks");

    // Contour block by block, welding the samples on shared faces.
    auto points = vtkSmartPointer<vtkPoints>::New();
    points->SetDataTypeToDouble();
    auto triangles = vtkSmartPointer<vtkCellArray>::New();
    struct KeyHash {
      size_t operator()(const std::array<double, 3>& k) const {
        uint64_t h = 1469598103934665603ULL;
        for (double v : k) {
          uint64_t bits;
          std::memcpy(&bits, &v, sizeof bits);
          h = (h ^ bits) * 1099511628211ULL;
        }
        return static_cast<size_t>(h);
      }
    };
    std::unordered_map<std::array<double, 3>, vtkIdType, KeyHash> welded;
    constexpr int ns = block_size + 1;
    constexpr size_t nsamples = static_cast<size_t>(ns) * ns * ns;
    std::vector<float> field(nsamples);
    std::vector<std::vector<float>> tube_fields;
    log::Progress progress(fmt::format("zone {} of {}: sampling and contouring", zi + 1, zones.size()),
                           static_cast<long>(blocks.size()));
    long zone_voxels = 0, zone_contoured = 0;
    for (const auto& [key, entries] : blocks) {
      progress.step();
      const long bi = key & ((1L << 21) - 1), bj = (key >> 21) & ((1L << 21) - 1), bk = key >> 42;
      const long o[3] = {bi * block_size, bj * block_size, bk * block_size};
      // Present tubes and their clamped distance fields.
      std::vector<size_t> present;
      for (const auto& e : entries)
        if (std::find(present.begin(), present.end(), e.first) == present.end()) present.push_back(e.first);
      std::sort(present.begin(), present.end());
      tube_fields.resize(present.size());
      std::vector<int> slot_of_tube(tubes.size(), -1);
      for (size_t p = 0; p < present.size(); ++p) {
        slot_of_tube[present[p]] = static_cast<int>(p);
        tube_fields[p].assign(nsamples, static_cast<float>(tubes[present[p]].band));
      }
      for (const auto& [ti, q] : entries) {
        const auto& sp = spheres_of(tubes[ti].node)[q];
        auto& f = tube_fields[static_cast<size_t>(slot_of_tube[ti])];
        const double reach = sp.radius + tubes[ti].band;
        long i0[3], i1[3];
        for (int a = 0; a < 3; ++a) {
          i0[a] = std::max(o[a], static_cast<long>(std::floor((sp.centre[a] - reach - lo[a]) / h)));
          i1[a] = std::min(o[a] + block_size, static_cast<long>(std::ceil((sp.centre[a] + reach - lo[a]) / h)));
        }
        const bool sinus = tubes[ti].node == -2;
        for (long kz = i0[2]; kz <= i1[2]; ++kz)
          for (long jy = i0[1]; jy <= i1[1]; ++jy)
            for (long ix = i0[0]; ix <= i1[0]; ++ix) {
              const Vec3 x(lo[0] + static_cast<double>(ix) * h, lo[1] + static_cast<double>(jy) * h,
                           lo[2] + static_cast<double>(kz) * h);
              const double d = (x - sp.centre).norm() - sp.radius;
              float& v = f[static_cast<size_t>((ix - o[0]) + ns * ((jy - o[1]) + ns * (kz - o[2])))];
              v = static_cast<float>(sinus ? smooth_min(v, d, 2.0) : std::min<double>(v, d));
            }
      }
      // The hierarchy restricted to the present vessels and their ancestors.
      std::vector<int> slot_of_node(nb, -1);
      int trunk_slot = -1, sinus_slot = -1;
      std::vector<int> active;
      for (size_t p = 0; p < present.size(); ++p) {
        const int node = tubes[present[p]].node;
        if (node == -1) trunk_slot = static_cast<int>(p);
        else if (node == -2) sinus_slot = static_cast<int>(p);
        else slot_of_node[static_cast<size_t>(node)] = static_cast<int>(p);
        for (int x = node; x >= 0; x = T.at(x).parent) active.push_back(x);
      }
      std::sort(active.begin(), active.end());
      active.erase(std::unique(active.begin(), active.end()), active.end());
      std::reverse(active.begin(), active.end());  // daughters before parents
      std::vector<int> position(nb, -1);
      for (size_t a = 0; a < active.size(); ++a) position[static_cast<size_t>(active[a])] = static_cast<int>(a);
      std::vector<Eval> value(active.size());
      float fmin = 1e30f, fmax = -1e30f;
      for (int kz = 0; kz < ns; ++kz)
        for (int jy = 0; jy < ns; ++jy)
          for (int ix = 0; ix < ns; ++ix) {
            const size_t idx = static_cast<size_t>(ix + ns * (jy + ns * kz));
            for (size_t a = 0; a < active.size(); ++a) {
              const auto& b = T.at(active[a]);
              const int slot = slot_of_node[static_cast<size_t>(active[a])];
              const double tv = slot >= 0 ? static_cast<double>(tube_fields[static_cast<size_t>(slot)][idx]) : b.band;
              const Eval tube{tv, b.noise, tv >= far_from(b.band)};
              if (b.outlet()) {
                value[a] = tube;
                continue;
              }
              const int pm = position[static_cast<size_t>(b.major)], pn = position[static_cast<size_t>(b.minor)];
              const Eval fm = pm >= 0 ? value[static_cast<size_t>(pm)] : T.absent[static_cast<size_t>(b.major)];
              const Eval fn = pn >= 0 ? value[static_cast<size_t>(pn)] : T.absent[static_cast<size_t>(b.minor)];
              value[a] = tree_union(tube, tree_union(fm, fn, b.blend_carina), b.blend_bif);
            }
            const double trunk = trunk_slot >= 0 ? tube_fields[static_cast<size_t>(trunk_slot)][idx] : T.root_band;
            const double sin = sinus_slot >= 0 ? tube_fields[static_cast<size_t>(sinus_slot)][idx] : T.root_band;
            const Eval root{smooth_min(trunk, sin, T.sinus_blend), 1.0,
                            trunk >= far_from(T.root_band) && sin >= T.root_band - 1.0};
            const Eval f0 = position[0] >= 0 ? value[static_cast<size_t>(position[0])] : T.absent[0];
            const Eval f1 = position[1] >= 0 ? value[static_cast<size_t>(position[1])] : T.absent[1];
            const Eval all = tree_union(root, tree_union(f0, f1, T.root_carina), T.root_bif);
            double f = all.value;
            // The roughness matters only at samples next to the wall (an edge the surface
            // crosses has both ends within a voxel and the noise of it): 2 voxels + 6 sigma.
            if (noise > 0 && std::abs(f) < std::min(3.0, 2 * h + 6 * noise * all.scale)) {
              const Vec3 x(lo[0] + static_cast<double>(o[0] + ix) * h, lo[1] + static_cast<double>(o[1] + jy) * h,
                           lo[2] + static_cast<double>(o[2] + kz) * h);
              f += noise * all.scale * roughness(x);
            }
            // A sample (almost) on the iso-surface would give several coincident contour
            // vertices, welded into a non-manifold edge: keep samples 1 % of a voxel off it.
            if (std::abs(f) < 0.01 * h) f = 0.01 * h;
            field[idx] = static_cast<float>(f);
            fmin = std::min(fmin, field[idx]);
            fmax = std::max(fmax, field[idx]);
          }
      zone_voxels += static_cast<long>(nsamples);
      if (!(fmin < 0 && fmax > 0)) continue;
      ++zone_contoured;
      auto image = vtkSmartPointer<vtkImageData>::New();
      image->SetDimensions(ns, ns, ns);
      image->SetOrigin(0, 0, 0);
      image->SetSpacing(1, 1, 1);
      auto scalars = vtkSmartPointer<vtkFloatArray>::New();
      scalars->SetName("lumen");
      scalars->SetArray(field.data(), static_cast<vtkIdType>(nsamples), 1);
      image->GetPointData()->SetScalars(scalars);
      auto contour = vtkSmartPointer<vtkFlyingEdges3D>::New();
      contour->SetInputData(image);
      contour->SetValue(0, 0.0);
      contour->ComputeNormalsOff();
      contour->ComputeGradientsOff();
      contour->ComputeScalarsOff();
      contour->Update();
      auto* piece = contour->GetOutput();
      std::vector<vtkIdType> id_of(static_cast<size_t>(piece->GetNumberOfPoints()));
      for (vtkIdType pid = 0; pid < piece->GetNumberOfPoints(); ++pid) {
        double p[3];
        piece->GetPoint(pid, p);
        const std::array<double, 3> global{p[0] + static_cast<double>(o[0]), p[1] + static_cast<double>(o[1]),
                                           p[2] + static_cast<double>(o[2])};
        const auto it = welded.find(global);
        if (it != welded.end()) {
          id_of[static_cast<size_t>(pid)] = it->second;
        } else {
          const vtkIdType nid = points->InsertNextPoint(lo[0] + h * global[0], lo[1] + h * global[1], lo[2] + h * global[2]);
          welded.emplace(global, nid);
          id_of[static_cast<size_t>(pid)] = nid;
        }
      }
      auto cell = vtkSmartPointer<vtkIdList>::New();
      auto* polys = piece->GetPolys();
      polys->InitTraversal();
      while (polys->GetNextCell(cell)) {
        const vtkIdType tri[3] = {id_of[static_cast<size_t>(cell->GetId(0))], id_of[static_cast<size_t>(cell->GetId(1))],
                                  id_of[static_cast<size_t>(cell->GetId(2))]};
        if (tri[0] == tri[1] || tri[1] == tri[2] || tri[0] == tri[2]) continue;
        triangles->InsertNextCell(3, tri);
      }
    }
    progress.finish();
    auto closed = vtkSmartPointer<vtkPolyData>::New();
    closed->SetPoints(points);
    closed->SetPolys(triangles);
    total_voxels += zone_voxels;
    total_blocks += static_cast<long>(blocks.size());
    contour_triangles += closed->GetNumberOfCells();
    {
      long extent[3];
      for (int a = 0; a < 3; ++a) extent[a] = hi_index[a] + 1;
      log::info("zone {} ({}, level {}): spacing {:.3f} mm, box {} x {} x {} voxels ({:.0f} MB as one dense float "
                "array), {} blocks of {}^3 samples ({:.1f} M float values, {:.2f} MB per block), {} contoured, "
                "{} triangles",
                zi + 1, Z.root < 0 ? std::string("trunk, root, RPA, LPA") : T.at(Z.root).name, Z.level, h, extent[0],
                extent[1], extent[2],
                static_cast<double>(extent[0]) * static_cast<double>(extent[1]) * static_cast<double>(extent[2]) * 4 / 1e6,
                blocks.size(), ns, static_cast<double>(zone_voxels) / 1e6, static_cast<double>(nsamples) * 4 / 1e6,
                zone_contoured, closed->GetNumberOfCells());
    }
    if (closed->GetNumberOfCells() == 0) throw NumericalError(fmt::format("zone {} of the tree has no iso-surface", zi + 1));

    // Open the zone's ends: each plane acts only near its own opening, on its own vessel.
    const vtkIdType npts = closed->GetNumberOfPoints();
    std::vector<double> cut_value(static_cast<size_t>(npts));
    std::vector<Vec3> cut_normal(static_cast<size_t>(npts));
    const double r_rvot = 0.5 * shape_.rvot_diameter;
    for (vtkIdType i = 0; i < npts; ++i) {
      const Vec3 x = point_of(closed, i);
      Vec3 normal = Vec3::Zero();
      double value = 100;
      if (Z.root < 0 && x.head<2>().norm() < 1.5 * r_rvot && x.z() < annulus_z() && x.z() < value)
        value = x.z(), normal = Vec3::UnitZ();
      int owner = -3;
      for (const auto& pl : planes) {
        if ((x - pl.centre).norm() >= pl.ball) continue;
        if (owner == -3) owner = nearest(x).node;
        if (owner != pl.owner) continue;
        const double v = (x - pl.centre).dot(pl.keep);
        if (v < value) value = v, normal = pl.keep;
      }
      cut_value[static_cast<size_t>(i)] = value;
      cut_normal[static_cast<size_t>(i)] = normal;
    }
    const long expected = static_cast<long>(planes.size()) + (Z.root < 0 ? 1 : 0);
    // First the plain cut. Where the opened piece is not a clean manifold with its loops
    // (rare), contour vertices near a plane slide along its normal to a fraction of a voxel
    // off it before the cut, as the patients' do (0.3 voxel there; less here, where a
    // hundred planes meet the odd tiny triangle that a wide slide would fold).
    vtkSmartPointer<vtkPolyData> open;
    SurfaceCheck piece_check;
    for (double keep_off_voxels : {0.0, 0.1, 0.05, 0.15}) {
      const double keep_off = keep_off_voxels * h;
      auto moved = vtkSmartPointer<vtkPolyData>::New();
      moved->DeepCopy(closed);
      auto clip_values = vtkSmartPointer<vtkFloatArray>::New();
      clip_values->SetName("clip");
      clip_values->SetNumberOfValues(npts);
      for (vtkIdType i = 0; i < npts; ++i) {
        double value = cut_value[static_cast<size_t>(i)];
        if (std::abs(value) < keep_off) {
          const double target = value >= 0 ? keep_off : -keep_off;
          const Vec3 x = point_of(closed, i) + (target - value) * cut_normal[static_cast<size_t>(i)];
          moved->GetPoints()->SetPoint(i, x.data());
          value = target;
        }
        clip_values->SetValue(i, static_cast<float>(value));
      }
      moved->GetPointData()->SetScalars(clip_values);
      auto clip = vtkSmartPointer<vtkClipPolyData>::New();
      clip->SetInputData(moved);
      clip->SetValue(0.0);
      auto tri = vtkSmartPointer<vtkTriangleFilter>::New();
      tri->SetInputConnection(clip->GetOutputPort());
      auto clean = vtkSmartPointer<vtkCleanPolyData>::New();
      clean->SetInputConnection(tri->GetOutputPort());
      clean->ToleranceIsAbsoluteOn();
      // With no slide, only coincident points merge: the opened piece is then exactly a
      // part of the contour (no fold, loops exactly in their planes; the slivers beside
      // the cuts go in the decimation). With a slide, slivers next to grid points merge.
      clean->SetAbsoluteTolerance(keep_off_voxels > 0 ? 0.003 * h : 0.0);
      clean->ConvertPolysToLinesOff();           // a triangle the merge degenerates goes
      clean->ConvertLinesToPointsOff();
      auto largest = vtkSmartPointer<vtkPolyDataConnectivityFilter>::New();
      largest->SetInputConnection(clean->GetOutputPort());
      largest->SetExtractionModeToLargestRegion();
      auto clean2 = vtkSmartPointer<vtkCleanPolyData>::New();
      clean2->SetInputConnection(largest->GetOutputPort());
      clean2->PointMergingOff();
      clean2->Update();
      open = vtkSmartPointer<vtkPolyData>::New();
      open->SetPoints(clean2->GetOutput()->GetPoints());
      open->SetPolys(clean2->GetOutput()->GetPolys());
      // A plain cut keeps a part of the contour, which cannot cross itself (each triangle
      // lies in its own voxel): only a slid piece needs the self-intersection check.
      piece_check = check_surface(open, keep_off_voxels > 0);
      if (piece_check.clean() && piece_check.boundary_loops == expected) break;
      log::verbose("zone {}: opening with the slide at {} voxel left {} boundary loops ({} expected), {} non-manifold "
                   "edges, {} non-manifold vertices, self-intersections: {}; retrying", zi + 1, keep_off_voxels,
                   piece_check.boundary_loops, expected, piece_check.nonmanifold_edges,
                   piece_check.nonmanifold_vertices, piece_check.self_intersects ? "yes" : "no");
    }
    if (!piece_check.clean() || piece_check.boundary_loops != expected)
      throw NumericalError(fmt::format(
          "zone {} of the tree ({}) does not open cleanly ({} boundary loops, {} expected, {} non-manifold edges, "
          "self-intersections: {}); change mesh/grid_spacing", zi + 1,
          Z.root < 0 ? std::string("root") : T.at(Z.root).name, piece_check.boundary_loops, expected,
          piece_check.nonmanifold_edges, piece_check.self_intersects ? "yes" : "no"));
    pieces[zi] = open;
  }
  {
    Vec3 lo = T.root_lo, hi = T.root_hi;
    for (const auto& b : T.branches) lo = lo.cwiseMin(b.lo), hi = hi.cwiseMax(b.hi);
    const Vec3 n = ((hi - lo) / finest).array().ceil();
    log::info("grid total: {:.1f} M float samples ({:.0f} MB) in {} blocks over {} zones, {} contour triangles; one "
              "dense grid at {:.3f} mm over the tree's box would be {:.0f} x {:.0f} x {:.0f} = {:.0f} M samples "
              "({:.1f} GB as float)", static_cast<double>(total_voxels) / 1e6,
              static_cast<double>(total_voxels) * 4 / 1e6, total_blocks, zones.size(), contour_triangles, finest,
              n.x(), n.y(), n.z(), n.prod() / 1e6, n.prod() * 4 / 1e9);
  }

  // Join the zones: one strip of triangles between the two loops of each boundary.
  auto points = vtkSmartPointer<vtkPoints>::New();
  points->SetDataTypeToDouble();
  auto polys = vtkSmartPointer<vtkCellArray>::New();
  std::vector<vtkIdType> offset(zones.size(), 0);
  std::vector<std::vector<std::vector<vtkIdType>>> loops(zones.size());
  for (size_t zi = 0; zi < zones.size(); ++zi) {
    auto* piece = pieces[zi].Get();
    offset[zi] = points->GetNumberOfPoints();
    for (vtkIdType i = 0; i < piece->GetNumberOfPoints(); ++i) points->InsertNextPoint(piece->GetPoint(i));
    auto ids = vtkSmartPointer<vtkIdList>::New();
    piece->GetPolys()->InitTraversal();
    while (piece->GetPolys()->GetNextCell(ids)) {
      const vtkIdType t3[3] = {ids->GetId(0) + offset[zi], ids->GetId(1) + offset[zi], ids->GetId(2) + offset[zi]};
      polys->InsertNextCell(3, t3);
    }
    loops[zi] = directed_boundary_loops(piece);
  }
  auto find_loop = [&](size_t zi, const Vec3& centre, const Vec3& normal, double radius) {
    auto* piece = pieces[zi].Get();
    double nearest_distance = 1e30, nearest_off = 0;
    size_t nearest_size = 0;
    for (const auto& loop : loops[zi]) {
      Vec3 mean = Vec3::Zero();
      double off = 0;
      for (auto id : loop) {
        const Vec3 p = point_of(piece, id);
        mean += p;
        off = std::max(off, std::abs((p - centre).dot(normal)));
      }
      mean /= static_cast<double>(loop.size());
      if (off < 0.01 * zones[zi].spacing && (mean - centre).norm() < radius) return loop;
      if ((mean - centre).norm() < nearest_distance)
        nearest_distance = (mean - centre).norm(), nearest_off = off, nearest_size = loop.size();
    }
    throw NumericalError(fmt::format(
        "tree: a zone boundary loop is missing (zone {}, near {:.2f} {:.2f} {:.2f}, local frame; the nearest loop, "
        "{} vertices, is {:.3f} mm away and {:.4f} mm off the plane); change mesh/grid_spacing", zi + 1, centre.x(),
        centre.y(), centre.z(), nearest_size, nearest_distance, nearest_off));
  };
  long strips = 0;
  for (size_t zi = 1; zi < zones.size(); ++zi) {
    const int bi = zones[zi].root;
    const auto& b = T.at(bi);
    const size_t pz = b.parent < 0 ? 0 : static_cast<size_t>(zone_of[static_cast<size_t>(b.parent)]);
    const double s_up = iface[static_cast<size_t>(bi)], s_down = s_up + gap[static_cast<size_t>(bi)];
    const Vec3 t = b.curve.tangent_at(s_up), c_up = b.curve.at(s_up), c_down = b.curve.at(s_down);
    auto A = find_loop(pz, c_up, t, b.radius);
    auto B = find_loop(zi, c_down, t, b.radius);
    for (auto& id : A) id += offset[pz];
    for (auto& id : B) id += offset[zi];
    std::reverse(B.begin(), B.end());  // now both turn the same way about the vessel
    auto P = [&](vtkIdType id) {
      double p[3];
      points->GetPoint(id, p);
      return Vec3(p[0], p[1], p[2]);
    };
    const Vec3 u = t.unitOrthogonal(), v = t.cross(u);
    auto turn = [&](const std::vector<vtkIdType>& loop, const Vec3& c) {
      double area = 0;
      for (size_t i = 0; i < loop.size(); ++i) {
        const Vec3 a = P(loop[i]) - c, d = P(loop[(i + 1) % loop.size()]) - c;
        area += a.cross(d).dot(t);
      }
      return area;
    };
    if (turn(A, c_up) * turn(B, c_down) <= 0)
      throw InternalError("tree: the two loops of a zone boundary turn opposite ways");
    // Start B where A starts (in angle about the vessel), parametrise both by arclength.
    auto angle = [&](const Vec3& p, const Vec3& c) {
      const Vec3 d = p - c;
      return std::atan2(d.dot(v), d.dot(u));
    };
    const double a0 = angle(P(A[0]), c_up);
    size_t j0 = 0;
    double best = 1e30;
    for (size_t j = 0; j < B.size(); ++j) {
      const double da = std::abs(std::remainder(angle(P(B[j]), c_down) - a0, 2 * pi));
      if (da < best) best = da, j0 = j;
    }
    std::rotate(B.begin(), B.begin() + static_cast<long>(j0), B.end());
    // Both loops go once round the vessel: parametrise them by the angle about its axis
    // (from A's first vertex), or by arclength where a loop doubles back in angle.
    auto params = [&](const std::vector<vtkIdType>& loop, const Vec3& c) {
      std::vector<double> tau(loop.size() + 1, 0.0);
      bool monotone = true;
      double prev = 0;
      for (size_t i = 1; i < loop.size(); ++i) {
        double a = std::remainder(angle(P(loop[i]), c) - a0, 2 * pi);
        if (a < 0) a += 2 * pi;
        if (a <= prev) monotone = false;
        tau[i] = prev = a / (2 * pi);
      }
      tau[loop.size()] = 1;
      if (!monotone) {
        for (size_t i = 0; i < loop.size(); ++i) tau[i + 1] = tau[i] + (P(loop[(i + 1) % loop.size()]) - P(loop[i])).norm();
        for (auto& x : tau) x /= tau.back();
      }
      return tau;
    };
    const bool flipped = turn(A, c_up) < 0;
    if (flipped) {  // make both loops turn positively about t (angles increase)...
      std::reverse(A.begin() + 1, A.end());
      std::reverse(B.begin() + 1, B.end());
    }  // ... and wind the strip's triangles the other way round
    const auto ta = params(A, c_up), tb = params(B, c_down);
    size_t i = 0, j = 0;
    const size_t na = A.size(), nbl = B.size();
    while (i < na || j < nbl) {
      const bool advance_a = j == nbl || (i < na && ta[i + 1] <= tb[j + 1]);
      // A's boundary edges run a_i -> a_(i+1) in its piece and B's b_(j+1) -> b_j (unflipped):
      // the strip uses each the other way.
      vtkIdType t3[3];
      if (advance_a) {
        t3[0] = A[(i + 1) % na], t3[1] = A[i % na], t3[2] = B[j % nbl];
        ++i;
      } else {
        t3[0] = B[j % nbl], t3[1] = B[(j + 1) % nbl], t3[2] = A[i % na];
        ++j;
      }
      if (flipped) std::swap(t3[0], t3[1]);
      polys->InsertNextCell(3, t3);
      ++strips;
    }
  }
  auto joined = vtkSmartPointer<vtkPolyData>::New();
  joined->SetPoints(points);
  joined->SetPolys(polys);
  const long expected_loops = 1 + T.outlets();
  {
    const auto pre = check_surface(joined, false);
    log::info("joined surface: {} triangles ({} in {} boundary strips), {} boundary loops (expected {}), "
              "{} non-manifold edges, {} inconsistent edges",
              joined->GetNumberOfCells(), strips, zones.size() - 1, pre.boundary_loops, expected_loops,
              pre.nonmanifold_edges, pre.inconsistent_edges);
    if (pre.boundary_loops != expected_loops || pre.nonmanifold_edges || pre.nonmanifold_vertices ||
        pre.inconsistent_edges)
      throw NumericalError(fmt::format(
          "the contoured tree is not one open surface ({} boundary loops, {} expected; {} non-manifold edges, {} "
          "non-manifold vertices); change mesh/grid_spacing", pre.boundary_loops, expected_loops,
          pre.nonmanifold_edges, pre.nonmanifold_vertices));
  }

  // The longest edge a collapse may leave near each vertex: a twelfth of the local
  // circumference, so the narrowest outlets keep 12 or more edges around.
  std::vector<double> max_edge(static_cast<size_t>(joined->GetNumberOfPoints()));
  for (vtkIdType i = 0; i < joined->GetNumberOfPoints(); ++i) {
    const auto n = nearest(point_of(joined, i));
    max_edge[static_cast<size_t>(i)] = 2 * pi * std::max(n.radius, 0.1) / 12.0;
  }

  const double current = static_cast<double>(joined->GetNumberOfCells());
  const double reduction = std::clamp(1.0 - static_cast<double>(m.target_triangles) / current, 0.0, 0.998);
  log::info("simplifying {} triangles to about {} (CGAL edge collapse, edges at most a twelfth of the local "
            "circumference)", joined->GetNumberOfCells(), static_cast<long>(current * (1 - reduction)));
  // Edge collapse can fold a thin stretch (a crotch between two walls) through itself. The
  // check finds the crossing triangles; the next attempt leaves the contour's own
  // triangles within 1.5 mm of them alone (their vertices may not move), and so on.
  vtkSmartPointer<vtkPolyData> surface;
  SurfaceCheck check;
  const Eigen::Matrix3d to_local = rotation_.transpose();
  const int attempts = 6;
  long frozen = 0;
  for (int attempt = 0; attempt < attempts; ++attempt) {
    surface = simplify_surface(joined, 1.0 - reduction, max_edge);
    orient_outward(surface, [this](const Vec3& x) { return lumen_local(x); });
    calibrate_tree_roughness(surface, m.surface_noise);
    surface = in_patient_frame(surface);
    check = check_surface(surface, false);
    if (check.clean() && check.boundary_loops == expected_loops) {
      const auto crossings = self_intersection_points(surface);
      check.self_intersects = !crossings.empty();
      if (crossings.empty()) break;
      for (const auto& c : crossings) {
        const Vec3 local = to_local * (c - shape_.origin);
        for (vtkIdType i = 0; i < joined->GetNumberOfPoints(); ++i)
          if (max_edge[static_cast<size_t>(i)] > 0 && (point_of(joined, i) - local).norm() < 1.5) {
            max_edge[static_cast<size_t>(i)] = 0;
            ++frozen;
          }
      }
      log::verbose("decimation attempt {}: {} crossing triangles (first at {:.2f} {:.2f} {:.2f}, patient frame, mm); "
                   "{} contour vertices near them kept as they are; retrying", attempt, crossings.size(),
                   crossings.front().x(), crossings.front().y(), crossings.front().z(), frozen);
      continue;
    }
    log::verbose("decimation attempt {} left {} non-manifold edges, {} non-manifold vertices, {} boundary loops; "
                 "retrying", attempt, check.nonmanifold_edges, check.nonmanifold_vertices, check.boundary_loops);
  }
  if (!check.clean() || check.boundary_loops != expected_loops)
    throw NumericalError(fmt::format(
        "the decimated tree is not a clean open surface after {} attempts ({} boundary loops, {} expected, "
        "{} non-manifold edges, {} non-manifold vertices, self-intersections: {}); change "
        "mesh/target_triangles, mesh/grid_spacing or mesh/surface_noise", attempts, check.boundary_loops,
        expected_loops, check.nonmanifold_edges, check.nonmanifold_vertices, check.self_intersects ? "yes" : "no"));
  set_length_unit(surface, "mm");
  return surface;
}

// As calibrate_roughness, with each vertex's offset measured in units of its local noise
// scale: the wide vessels' RMS roughness equals `sigma`, a narrow one's sigma r / 4 mm.
void ArteryModel::calibrate_tree_roughness(vtkPolyData* surface, double sigma) const {
  if (sigma <= 0) return;
  auto* points = surface->GetPoints();
  const vtkIdType n = points->GetNumberOfPoints();
  std::vector<double> offset(static_cast<size_t>(n)), scale(static_cast<size_t>(n));
  double sq = 0;
  for (vtkIdType i = 0; i < n; ++i) {
    double p[3];
    points->GetPoint(i, p);
    double sc = 1;
    offset[static_cast<size_t>(i)] = tree_lumen(Vec3(p[0], p[1], p[2]), &sc);
    scale[static_cast<size_t>(i)] = std::max(sc, 1e-3);
    sq += std::pow(offset[static_cast<size_t>(i)] / scale[static_cast<size_t>(i)], 2);
  }
  const double rms = std::sqrt(sq / static_cast<double>(std::max<vtkIdType>(n, 1)));
  if (rms <= 0) return;
  move_along_lumen_gradient(points, offset, sigma / rms);
  log::verbose("surface roughness: RMS {:.3f} mm (in local noise units) before calibration, {:.3f} mm requested",
               rms, sigma);
}

}  // namespace pulmo::synth
