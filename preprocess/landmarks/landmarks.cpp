#include "preprocess/landmarks/landmarks.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <map>
#include <numeric>

#include <fmt/format.h>
#include <vtkCellArray.h>
#include <vtkIdList.h>
#include <vtkPolyData.h>

#include "pipeline/errors.hpp"
#include "pipeline/log.hpp"
#include "pipeline/tags.hpp"
#include "preprocess/landmarks/centreline.hpp"

namespace pulmo::landmarks {

void declare_parameters(Parameters& p) {
  const Options d;
  p.integer("centreline/skeleton_triangles", d.skeleton_triangles,
            "the mean curvature flow runs on a copy of the surface decimated to at most this many triangles "
            "(0: the whole surface)", 0)
      .real("centreline/step", d.step, "m", "spacing of the sections along the centreline", 1e-5, 0.01)
      .real("centreline/smoothing", d.smoothing, "m",
            "Gaussian width with which the line through the section centroids is smoothed", 0, 0.05)
      .real("landmarks/sinus_ratio", d.sinus_ratio, "",
            "sinuses exist when the three-lobe fit of a root section reaches this ratio of the wall radius at "
            "the lobes to that at the commissures, (mean + A3) / (mean - A3)", 1, 10)
      .real("landmarks/sinus_search", d.sinus_search, "",
            "the sinuses are looked for within this many inlet diameters of the inlet", 0.1, 20)
      .real("landmarks/lobe_fraction", d.lobe_fraction, "",
            "the sinus extends on either side of its peak as far as the three-lobe amplitude stays above this "
            "fraction of the peak; the sino-tubular junction lies half that extent past the sinus centre", 0.01, 0.9)
      .real("landmarks/ring_offset", d.ring_offset, "m",
            "with sinuses: the ring (stent) plane lies this far past the sino-tubular junction (pulmo-synth's "
            "artery/ring_offset)", 0, 0.05)
      .real("landmarks/ring_distance", d.ring_distance, "",
            "without sinuses: the ring plane lies this many inlet diameters along the centreline from the inlet",
            0.05, 20)
      .real("landmarks/commissure_azimuth", d.commissure_azimuth, "degree",
            "without sinuses: commissure k lies at this azimuth + 120 k from the direction of the largest outlet "
            "(right-handed about the downstream normal)", -360, 360)
      .selection("landmarks/commissure_fit", d.commissure_fit, {"three_lobe", "harmonics"},
                 "with sinuses: commissures at the minima of the least-squares cos(3 theta) fit of the wall radius "
                 "(120 degrees apart), or at the minima of a six-harmonic fit within 30 degrees of those (unequal "
                 "sinuses)")
      .real("landmarks/commissure_height", d.commissure_height, "m",
            "the commissure points lie on the wall this far upstream of the ring plane", 0, 0.05)
      .real("landmarks/axis_window", d.axis_window, "",
            "the valve axis is the line through the section centroids over this many ring diameters upstream of "
            "the ring plane", 0.05, 5)
      .real("landmarks/loop_clearance", d.loop_clearance, "",
            "a second wall loop of the ring plane within this many ring radii of the ring centre is refused", 0,
            20);
}

Options options_from(const Parameters& p) {
  Options o;
  o.skeleton_triangles = p.get_int("centreline/skeleton_triangles");
  o.step = p.get_real("centreline/step");
  o.smoothing = p.get_real("centreline/smoothing");
  o.sinus_ratio = p.get_real("landmarks/sinus_ratio");
  o.sinus_search = p.get_real("landmarks/sinus_search");
  o.lobe_fraction = p.get_real("landmarks/lobe_fraction");
  o.ring_offset = p.get_real("landmarks/ring_offset");
  o.ring_distance = p.get_real("landmarks/ring_distance");
  o.commissure_azimuth = p.get_real("landmarks/commissure_azimuth");
  o.commissure_fit = p.get_text("landmarks/commissure_fit");
  o.commissure_height = p.get_real("landmarks/commissure_height");
  o.axis_window = p.get_real("landmarks/axis_window");
  o.loop_clearance = p.get_real("landmarks/loop_clearance");
  return o;
}

namespace {

constexpr int azimuth_bins = 180;
double mm(double m) { return m * 1e3; }
double deg(double r) { return r * 180 / M_PI; }
double rad(double d) { return d * M_PI / 180; }
double wrap360(double a) {
  a = std::fmod(a, 360.0);
  return a < 0 ? a + 360 : a;
}

struct Cap {
  int tag = 0;
  double area = 0;
  Vec3 centroid = Vec3::Zero(), normal = Vec3::Zero();  // normal: outward, unit
};

std::map<int, Cap> caps_of(vtkPolyData* surface, const std::vector<int>& tags) {
  std::map<int, Cap> caps;
  auto ids = vtkSmartPointer<vtkIdList>::New();
  vtkCellArray* polys = surface->GetPolys();
  polys->InitTraversal();
  // Polygons only: the cell index of a polygon counts the vertices, lines and strips before it.
  const vtkIdType offset = surface->GetNumberOfVerts() + surface->GetNumberOfLines();
  vtkIdType cell = offset;
  while (polys->GetNextCell(ids)) {
    const int tag = size_t(cell) < tags.size() ? tags[size_t(cell)] : tag_wall;
    ++cell;
    if (tag < tag_inlet) continue;
    Cap& c = caps[tag];
    c.tag = tag;
    Vec3 p0, p1, p2;
    surface->GetPoint(ids->GetId(0), p0.data());
    for (vtkIdType k = 1; k + 1 < ids->GetNumberOfIds(); ++k) {
      surface->GetPoint(ids->GetId(k), p1.data());
      surface->GetPoint(ids->GetId(k + 1), p2.data());
      const Vec3 an = 0.5 * (p1 - p0).cross(p2 - p0);
      const double a = an.norm();
      c.area += a;
      c.centroid += a * (p0 + p1 + p2) / 3;
      c.normal += an;
    }
  }
  for (auto& [tag, c] : caps) {
    if (c.area > 0) c.centroid /= c.area;
    if (c.normal.norm() > 0) c.normal.normalize();
  }
  return caps;
}

// ---------------------------------------------------------------- polylines

std::vector<double> arc_lengths(const std::vector<Vec3>& p) {
  std::vector<double> s(p.size(), 0.0);
  for (size_t i = 1; i < p.size(); ++i) s[i] = s[i - 1] + (p[i] - p[i - 1]).norm();
  return s;
}

Vec3 at_arc_length(const std::vector<Vec3>& p, const std::vector<double>& s, double t) {
  if (t <= s.front()) return p.front();
  if (t >= s.back()) return p.back();
  const size_t i = size_t(std::upper_bound(s.begin(), s.end(), t) - s.begin());
  const double w = (t - s[i - 1]) / std::max(1e-300, s[i] - s[i - 1]);
  return (1 - w) * p[i - 1] + w * p[i];
}

std::vector<Vec3> resample(const std::vector<Vec3>& p, double step) {
  const auto s = arc_lengths(p);
  std::vector<Vec3> out;
  for (double t = 0; t <= s.back() + 1e-12; t += step) out.push_back(at_arc_length(p, s, t));
  if (out.size() < 2) out = {p.front(), p.back()};
  return out;
}

// Gaussian smoothing over samples (width sigma samples), the ends reflected through the end
// points (p_{-k} = 2 p_0 - p_k), which keeps the end points and a straight line in place.
std::vector<Vec3> smooth(const std::vector<Vec3>& p, double sigma) {
  if (sigma < 0.5 || p.size() < 3) return p;
  const int n = int(p.size()), half = int(std::ceil(3 * sigma));
  auto sample = [&](int i) -> Vec3 {
    if (i < 0) return 2 * p.front() - p[size_t(std::min(-i, n - 1))];
    if (i >= n) return 2 * p.back() - p[size_t(std::max(2 * (n - 1) - i, 0))];
    return p[size_t(i)];
  };
  std::vector<Vec3> out(p.size());
  for (int i = 0; i < n; ++i) {
    Vec3 acc = Vec3::Zero();
    double w = 0;
    for (int k = -half; k <= half; ++k) {
      const double g = std::exp(-0.5 * k * k / (sigma * sigma));
      acc += g * sample(i + k);
      w += g;
    }
    out[size_t(i)] = acc / w;
  }
  out.front() = p.front();
  return out;
}

std::vector<Vec3> tangents_of(const std::vector<Vec3>& p, int half) {
  std::vector<Vec3> t(p.size());
  const int n = int(p.size());
  for (int i = 0; i < n; ++i) {
    const int a = std::max(0, i - half), b = std::min(n - 1, i + half);
    Vec3 d = p[size_t(b)] - p[size_t(a)];
    t[size_t(i)] = d.norm() > 0 ? d.normalized() : (i ? t[size_t(i - 1)] : Vec3::UnitZ());
  }
  return t;
}

// ---------------------------------------------------------------- sections

struct Fourier {
  double a0 = 0;
  std::vector<double> a, b;  // a[k] cos(k theta) + b[k] sin(k theta), k = 0..order
  double operator()(double th) const {
    double v = a0;
    for (size_t k = 1; k < a.size(); ++k) v += a[k] * std::cos(double(k) * th) + b[k] * std::sin(double(k) * th);
    return v;
  }
};

// Least-squares Fourier series of equally spaced samples (the DFT), NaN samples skipped
// (then approximate). `order` harmonics.
Fourier fourier(const std::vector<double>& r, int order) {
  Fourier f;
  f.a.assign(size_t(order + 1), 0.0);
  f.b.assign(size_t(order + 1), 0.0);
  const int n = int(r.size());
  int used = 0;
  for (int i = 0; i < n; ++i)
    if (std::isfinite(r[size_t(i)])) f.a0 += r[size_t(i)], ++used;
  if (!used) return f;
  f.a0 /= used;
  for (int k = 1; k <= order; ++k)
    for (int i = 0; i < n; ++i) {
      if (!std::isfinite(r[size_t(i)])) continue;
      const double th = 2 * M_PI * i / n;
      f.a[size_t(k)] += 2.0 / used * (r[size_t(i)] - f.a0) * std::cos(k * th);
      f.b[size_t(k)] += 2.0 / used * (r[size_t(i)] - f.a0) * std::sin(k * th);
    }
  return f;
}

Section measure_section(const SurfaceCutter& cutter, const Vec3& point, const Vec3& normal, const Vec3& reference,
                        double s, Loop* loop_out = nullptr) {
  Section sec;
  sec.s = s;
  sec.point = point;
  sec.normal = normal.normalized();
  const auto loops = cutter.cut({point, sec.normal});
  const int k = enclosing_loop(loops, point, sec.normal);
  if (k < 0) return sec;
  const Loop& loop = loops[size_t(k)];
  sec.valid = true;
  sec.area = loop_area(loop, sec.normal);
  sec.diameter = std::sqrt(4 * sec.area / M_PI);
  sec.centroid = loop_centroid(loop, sec.normal);
  const auto [e1, e2] = plane_frame(sec.normal, reference);
  sec.star = star_shaped(loop, sec.centroid, e1, e2);
  const auto r = radius_by_azimuth(loop, sec.centroid, e1, e2, azimuth_bins);
  const Fourier f = fourier(r, 6);
  sec.mean_radius = f.a0;
  sec.lobe = std::hypot(f.a[3], f.b[3]);
  sec.min_radius = 1e30, sec.max_radius = 0;
  for (int b = 0; b < 360; ++b) {
    const double v = f(2 * M_PI * b / 360);
    sec.min_radius = std::min(sec.min_radius, v), sec.max_radius = std::max(sec.max_radius, v);
  }
  if (loop_out) *loop_out = loop;
  return sec;
}

std::vector<Section> measure_along(const SurfaceCutter& cutter, const std::vector<Vec3>& line,
                                   const std::vector<Vec3>& tangents, const Vec3& reference) {
  const auto s = arc_lengths(line);
  std::vector<Section> out(line.size());
  for (size_t i = 0; i < line.size(); ++i) out[i] = measure_section(cutter, line[i], tangents[i], reference, s[i]);
  return out;
}

// Running mean of a profile quantity over +-half samples.
std::vector<double> running_mean(const std::vector<double>& v, int half) {
  std::vector<double> out(v.size());
  for (int i = 0; i < int(v.size()); ++i) {
    double acc = 0;
    int n = 0;
    for (int k = std::max(0, i - half); k <= std::min(int(v.size()) - 1, i + half); ++k) acc += v[size_t(k)], ++n;
    out[size_t(i)] = acc / n;
  }
  return out;
}

// Least-squares line through points: centre and unit direction (oriented along `along`).
std::pair<Vec3, Vec3> fit_line(const std::vector<Vec3>& pts, const Vec3& along) {
  Vec3 c = Vec3::Zero();
  for (const auto& p : pts) c += p;
  c /= double(pts.size());
  Eigen::Matrix3d m = Eigen::Matrix3d::Zero();
  for (const auto& p : pts) m += (p - c) * (p - c).transpose();
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(m);
  Vec3 d = es.eigenvectors().col(2).normalized();
  if (d.dot(along) < 0) d = -d;
  return {c, d};
}

double section_at(const std::vector<Section>& prof, double s, double Section::*field) {
  for (size_t i = 1; i < prof.size(); ++i)
    if (prof[i].s >= s) {
      const double w = (s - prof[i - 1].s) / std::max(1e-300, prof[i].s - prof[i - 1].s);
      return (1 - w) * prof[i - 1].*field + w * prof[i].*field;
    }
  return prof.back().*field;
}

}  // namespace

Result find_landmarks(vtkPolyData* capped, const Options& o, const std::string& file) {
  Result res;
  const auto tags = read_cell_tags(capped, file);
  const auto caps = caps_of(capped, tags);
  require_input(caps.count(tag_inlet) && caps.at(tag_inlet).area > 0,
                fmt::format("{}: no inlet: no cell has CellEntityIds {} (pulmo-surface tags the inlet cap {}), so "
                            "the centreline has nowhere to start",
                            file, tag_inlet, tag_inlet));
  const Cap& inlet = caps.at(tag_inlet);
  res.inlet_centre = inlet.centroid;
  res.inlet_diameter = std::sqrt(4 * inlet.area / M_PI);
  const Cap* largest = nullptr;
  for (const auto& [tag, c] : caps)
    if (tag >= tag_first_outlet && (!largest || c.area > largest->area)) largest = &c;
  res.largest_outlet_tag = largest ? largest->tag : 0;

  // 1. The skeleton and its path from the inlet towards the largest outlet (the trunk).
  const Skeleton sk = mcf_skeleton(capped, o.skeleton_triangles, file);
  res.skeleton_nodes = long(sk.nodes.size());
  res.input_triangles = sk.input_triangles;
  res.skeleton_triangles = sk.triangles_used;
  res.skeleton_s = sk.skeleton_s;
  res.decimation_s = sk.decimation_s;
  const int start = nearest_node(sk, inlet.centroid);
  const int end = largest ? nearest_node(sk, largest->centroid) : farthest_node(sk, start);
  const auto path = skeleton_path(sk, start, end);
  require_input(path.size() >= 2, file + ": the skeleton does not connect the inlet to the rest of the artery");
  for (int i : path) res.skeleton_path.push_back(sk.nodes[size_t(i)]);
  log::verbose("centreline: skeleton path of {} nodes from {:.1f} mm inside the inlet to the {}", path.size(),
               mm((sk.nodes[size_t(path.front())] - inlet.centroid).dot(-inlet.normal)),
               largest ? fmt::format("largest outlet (tag {})", largest->tag) : std::string("farthest node"));
  // The line from the inlet cap's centre along the path (nodes within a quarter inlet diameter
  // of the inlet plane dropped: the flow leaves a short spur towards a flat cap), only as far as
  // the search needs: the sinus window or the ring distance, plus one inlet diameter.
  const double s_limit = (std::max(o.sinus_search, o.ring_distance) + 1.0) * res.inlet_diameter;
  std::vector<Vec3> poly{inlet.centroid};
  for (const auto& p : res.skeleton_path)
    if ((p - inlet.centroid).dot(-inlet.normal) > 0.25 * res.inlet_diameter || poly.size() > 1) poly.push_back(p);
  if (largest) poly.push_back(largest->centroid);
  {
    const auto s = arc_lengths(poly);
    size_t keep = poly.size();
    for (size_t i = 0; i < poly.size(); ++i)
      if (s[i] > s_limit) {
        keep = i + 1;
        break;
      }
    poly.resize(keep);
  }

  // 2. Sections normal to the centreline; the centreline moved to their centroids (3 passes).
  const auto t0 = std::chrono::steady_clock::now();
  const SurfaceCutter cutter(capped);
  const Vec3 reference = largest ? Vec3(largest->centroid - inlet.centroid) : Vec3::UnitX();
  const double sigma = o.smoothing / o.step;
  const int half = std::max(1, int(std::lround(o.smoothing / o.step)));
  std::vector<Vec3> line = smooth(resample(poly, o.step), sigma);
  std::vector<Section> prof;
  for (int pass = 0; pass < 3; ++pass) {
    prof = measure_along(cutter, line, tangents_of(line, half), reference);
    std::vector<Vec3> moved = line;
    // A centroid more than 0.15 diameters off the line (a section across a junction, or along
    // the vessel) is not where the centreline goes; sections against the inlet cap (whose plane
    // they nearly share) keep their point; and a point moves by at most 0.05 inlet diameters a
    // pass, so that sections across a junction cannot fold the line.
    const double max_move = 0.05 * res.inlet_diameter;
    for (size_t i = 1; i < line.size(); ++i) {
      const Vec3 d = prof[i].centroid - line[i];
      if (prof[i].valid && prof[i].star && prof[i].s >= 0.25 * res.inlet_diameter &&
          d.norm() < 0.15 * std::min(prof[i].diameter, res.inlet_diameter))
        moved[i] = line[i] + (d.norm() > max_move ? Vec3(d * (max_move / d.norm())) : d);
    }
    line = smooth(resample(moved, o.step), sigma);
  }
  const auto tangents = tangents_of(line, half);
  prof = measure_along(cutter, line, tangents, reference);
  const auto line_s = arc_lengths(line);
  // The vessel as far as the sections surround the centreline from the inlet on.
  double s_max = 0;
  for (size_t i = 1; i < prof.size(); ++i) {
    if (!prof[i].valid) {
      if (prof[i].s > 0.25 * res.inlet_diameter) break;
      continue;
    }
    s_max = prof[i].s;
  }
  res.profile = prof;
  res.centreline = line;

  // 3. Sinuses: the three-lobe amplitude of the root sections.
  SinusDetection& sd = res.sinus;
  const double s_search = std::min(s_max, o.sinus_search * res.inlet_diameter);
  sd.criterion = fmt::format(
      "largest (mean + A3) / (mean - A3) of r(theta) (three-lobe Fourier amplitude A3 about the section centroid, "
      "running mean over 2 mm; star-shaped sections narrower than 1.5 inlet diameters) within {:.3g} inlet "
      "diameters of the inlet >= landmarks/sinus_ratio = {:.4g}",
      o.sinus_search, o.sinus_ratio);
  std::vector<double> lobe(prof.size(), 0.0), ratio(prof.size(), 0.0);
  const double s_skip = 0.25 * res.inlet_diameter;  // sections against the inlet cap are not the root's
  for (size_t i = 0; i < prof.size(); ++i)
    if (prof[i].valid && prof[i].star && prof[i].s >= s_skip && prof[i].s <= s_search &&
        prof[i].diameter < 1.5 * res.inlet_diameter)  // not a section across a junction
      lobe[i] = prof[i].lobe, ratio[i] = prof[i].lobe_ratio();
  const int lobe_half = std::max(1, int(std::lround(1e-3 / o.step)));
  lobe = running_mean(lobe, lobe_half);
  ratio = running_mean(ratio, lobe_half);
  size_t ipk = 0, irt = 0;
  for (size_t i = 0; i < prof.size(); ++i) {
    if (lobe[i] > lobe[ipk]) ipk = i;
    if (ratio[i] > ratio[irt]) irt = i;
  }
  sd.peak_lobe_ratio = ratio[irt];
  sd.s_peak = prof[ipk].s;
  sd.detected = sd.peak_lobe_ratio >= o.sinus_ratio && lobe[ipk] > 0;

  double s_ring = 0;
  if (sd.detected) {
    // The lobe core: where the amplitude is at least half its peak.
    size_t i0 = ipk, i1 = ipk;
    while (i0 > 0 && lobe[i0 - 1] >= 0.5 * lobe[ipk]) --i0;
    while (i1 + 1 < prof.size() && lobe[i1 + 1] >= 0.5 * lobe[ipk]) ++i1;
    sd.lobe_start = prof[i0].s;
    sd.lobe_end = prof[i1].s;
    // The widest level of the sinuses: the centre of the least-squares circle through the
    // lobe meridian (s, largest wall radius) over the core; the largest radius's level if the
    // fit is degenerate.
    {
      Eigen::MatrixXd a(int(i1 - i0 + 1), 3);
      Eigen::VectorXd b(int(i1 - i0 + 1));
      size_t imax = i0;
      for (size_t i = i0; i <= i1; ++i) {
        const double x = prof[i].s, y = prof[i].max_radius;
        a.row(int(i - i0)) << x, y, 1.0;
        b(int(i - i0)) = x * x + y * y;
        if (prof[i].max_radius > prof[imax].max_radius) imax = i;
      }
      double centre = prof[imax].s;
      if (i1 - i0 >= 4) {
        const Eigen::Vector3d x = a.colPivHouseholderQr().solve(b);
        if (std::isfinite(x(0)) && 0.5 * x(0) > sd.lobe_start && 0.5 * x(0) < sd.lobe_end) centre = 0.5 * x(0);
      }
      sd.s_widest = centre;
    }
    // The sinus extent: as far on either side of the peak as the lobe amplitude stays at or above
    // landmarks/lobe_fraction of the peak (interpolated between sections; a local minimum of the
    // amplitude that stays above it, the surface roughness's floor, ends the walk too).
    const double threshold = o.lobe_fraction * lobe[ipk];
    auto walk = [&](int step) {
      int i = int(ipk);
      while (true) {
        const int j = i + step;
        if (j < 0 || j >= int(prof.size()) || prof[size_t(j)].s < s_skip || prof[size_t(j)].s > s_search)
          return prof[size_t(i)].s;
        if (lobe[size_t(j)] < threshold)
          return prof[size_t(i)].s + (lobe[size_t(i)] - threshold) / (lobe[size_t(i)] - lobe[size_t(j)]) *
                                         (prof[size_t(j)].s - prof[size_t(i)].s);
        if (lobe[size_t(j)] > lobe[size_t(i)] && lobe[size_t(i)] < 0.3 * lobe[ipk]) return prof[size_t(i)].s;
        i = j;
      }
    };
    sd.extent_start = walk(-1);
    sd.extent_end = walk(+1);
    // The sinus taken as symmetric about its widest level: the annulus and the sino-tubular
    // junction lie half the lobe extent before and past it.
    const double half_length = 0.5 * (sd.extent_end - sd.extent_start);
    sd.s_annulus = sd.s_widest - half_length;
    sd.s_stj = sd.s_widest + half_length;
    sd.d_annulus = section_at(prof, sd.s_annulus, &Section::diameter);
    sd.d_widest = section_at(prof, sd.s_widest, &Section::diameter);
    sd.d_stj = section_at(prof, sd.s_stj, &Section::diameter);
    s_ring = sd.s_stj + o.ring_offset;
  } else {
    s_ring = o.ring_distance * res.inlet_diameter;
  }
  res.s_ring = s_ring;
  require_input(s_ring <= s_max - o.step,
                fmt::format("{}: the ring plane lies outside the vessel: the centreline runs out {:.1f} mm from the "
                            "inlet, before the ring plane at {:.1f} mm ({})",
                            file, mm(s_max), mm(s_ring),
                            sd.detected ? "the sino-tubular junction + landmarks/ring_offset"
                                        : fmt::format("landmarks/ring_distance = {:.3g} inlet diameters of {:.1f} mm",
                                                      o.ring_distance, mm(res.inlet_diameter))));

  // 4. The valve axis: the line through the centroids of sections normal to it over
  // axis_window ring diameters upstream of the ring plane (twice refitted).
  const double d_ring0 = section_at(prof, s_ring, &Section::diameter);
  const double s_from = std::max(0.25 * res.inlet_diameter, s_ring - o.axis_window * d_ring0);
  std::vector<Vec3> window;
  for (const auto& sec : prof)
    if (sec.valid && sec.s >= s_from && sec.s <= s_ring) window.push_back(sec.centroid);
  require_input(window.size() >= 3, fmt::format("{}: too few sections between {:.1f} and {:.1f} mm from the inlet "
                                                "to fit the valve axis", file, mm(s_from), mm(s_ring)));
  const Vec3 ring_on_line = at_arc_length(line, line_s, s_ring);
  const Vec3 along = at_arc_length(line, line_s, s_ring) - at_arc_length(line, line_s, s_from);
  auto [c, n] = fit_line(window, along);
  for (int pass = 0; pass < 2; ++pass) {
    const double t_from = (at_arc_length(line, line_s, s_from) - c).dot(n), t_to = (ring_on_line - c).dot(n);
    std::vector<Vec3> pts;
    for (double t = t_from; t <= t_to + 1e-12; t += o.step) {
      const Section sec = measure_section(cutter, c + t * n, n, reference, 0);
      if (sec.valid) pts.push_back(sec.centroid);
    }
    if (pts.size() < 3) break;
    std::tie(c, n) = fit_line(pts, n);
  }
  res.ring_normal = n;

  // 5. The ring: the wall loop of the plane normal to the axis at s_ring; its centroid.
  const Vec3 p0 = ring_on_line;
  const auto ring_loops = cutter.cut({p0, n});
  int k = enclosing_loop(ring_loops, p0, n);
  require_input(k >= 0, fmt::format("{}: the ring plane {:.1f} mm from the inlet does not surround the "
                                    "centreline: it lies outside the vessel", file, mm(s_ring)));
  res.ring_loop = ring_loops[size_t(k)];
  res.ring_point = loop_centroid(res.ring_loop, n);
  res.ring_diameter = std::sqrt(4 * loop_area(res.ring_loop, n) / M_PI);
  int near = 0;
  for (size_t i = 0; i < ring_loops.size(); ++i)
    if (int(i) != k && loop_distance(ring_loops[i], res.ring_point) < o.loop_clearance * 0.5 * res.ring_diameter)
      ++near;
  require_input(near == 0,
                fmt::format("{}: the ring plane {:.1f} mm from the inlet cuts the wall in {} loops within {:.1f} mm of "
                            "the centreline (it crosses another vessel too), so the valve cannot sit there",
                            file, mm(s_ring), near + 1, mm(o.loop_clearance * 0.5 * res.ring_diameter)));

  // 6. Commissure azimuths, from the reference: the largest outlet's direction in the plane.
  const auto [e1, e2] = plane_frame(n, largest ? Vec3(largest->centroid - res.ring_point) : reference);
  res.reference = e1;
  std::array<double, 3> az{};
  if (sd.detected) {
    res.commissure_method = "sinus lobes";
    // r(theta) about the axis, averaged over the sections of the lobe core (normal to the axis).
    std::vector<double> sum(azimuth_bins, 0.0);
    std::vector<int> count(azimuth_bins, 0);
    const double t_a = (at_arc_length(line, line_s, sd.lobe_start) - c).dot(n);
    const double t_b = (at_arc_length(line, line_s, sd.lobe_end) - c).dot(n);
    for (double t = t_a; t <= t_b + 1e-12; t += o.step) {
      const Vec3 q = c + t * n;
      const auto loops = cutter.cut({q, n});
      const int j = enclosing_loop(loops, q, n);
      if (j < 0) continue;
      const auto r = radius_by_azimuth(loops[size_t(j)], q, e1, e2, azimuth_bins);
      double mean = 0;
      int m = 0;
      for (double v : r)
        if (std::isfinite(v)) mean += v, ++m;
      if (!m) continue;
      mean /= m;
      for (int b = 0; b < azimuth_bins; ++b)
        if (std::isfinite(r[size_t(b)])) sum[size_t(b)] += r[size_t(b)] - mean, ++count[size_t(b)];
    }
    std::vector<double> avg(azimuth_bins, std::numeric_limits<double>::quiet_NaN());
    for (int b = 0; b < azimuth_bins; ++b)
      if (count[size_t(b)]) avg[size_t(b)] = sum[size_t(b)] / count[size_t(b)];
    const Fourier f = fourier(avg, 6);
    // Three-lobe model a3 cos 3t + b3 sin 3t: lobes at phase/3 + 120 k, commissures 60 degrees on.
    const double lobe0 = std::atan2(f.b[3], f.a[3]) / 3;
    for (int j = 0; j < 3; ++j) {
      const double guess = lobe0 + rad(60 + 120 * j);
      double best = guess;
      if (o.commissure_fit == "harmonics") {
        // The minimum of the six-harmonic fit within 30 degrees of the three-lobe minimum.
        double vbest = f(guess);
        for (double dt = -rad(30); dt <= rad(30); dt += rad(0.1))
          if (f(guess + dt) < vbest) vbest = f(guess + dt), best = guess + dt;
      }
      az[size_t(j)] = wrap360(deg(best));
      log::verbose("commissure {}: three-lobe minimum at {:.1f} degrees, six-harmonic minimum within 30 degrees "
                   "at {:.1f}", j, wrap360(deg(guess)), az[size_t(j)]);
    }
    std::sort(az.begin(), az.end());
  } else {
    res.commissure_method = "largest outlet";
    for (int j = 0; j < 3; ++j) az[size_t(j)] = wrap360(o.commissure_azimuth + 120 * j);
  }
  res.commissure_azimuths_deg = az;
  auto direction = [&](double a) { return Vec3(std::cos(rad(a)) * e1 + std::sin(rad(a)) * e2); };

  // 7. Points on the wall: stent vertices in the ring plane, commissures below it.
  for (int j = 0; j < 6; ++j) {
    const double a0 = az[size_t(j / 2)], a1 = az[size_t((j / 2 + 1) % 3)];
    const double a = j % 2 == 0 ? a0 : a0 + 0.5 * wrap360(a1 - a0);
    Vec3 hit;
    require_input(ray_exit(res.ring_loop, res.ring_point, direction(a), &hit),
                  fmt::format("{}: no wall in the ring plane at azimuth {:.0f} degrees", file, a));
    res.stent_vertices[size_t(j)] = hit;
  }
  const Vec3 q = res.ring_point - o.commissure_height * n;
  const auto comm_loops = cutter.cut({q, n});
  const int jc = enclosing_loop(comm_loops, q, n);
  require_input(jc >= 0, fmt::format("{}: the plane of the commissures, {:.1f} mm upstream of the ring plane, does "
                                     "not surround the axis", file, mm(o.commissure_height)));
  res.commissure_loop = comm_loops[size_t(jc)];
  for (int j = 0; j < 3; ++j) {
    Vec3 hit;
    require_input(ray_exit(res.commissure_loop, q, direction(az[size_t(j)]), &hit),
                  fmt::format("{}: no wall at commissure azimuth {:.0f} degrees", file, az[size_t(j)]));
    res.commissures[size_t(j)] = hit;
  }
  res.sections_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return res;
}

namespace {
nlohmann::json mm3(const Vec3& v) { return {mm(v.x()), mm(v.y()), mm(v.z())}; }
nlohmann::json unit3(const Vec3& v) { return {v.x(), v.y(), v.z()}; }
double round3(double v) { return std::round(v * 1e3) / 1e3; }
double round5(double v) { return std::round(v * 1e5) / 1e5; }
}  // namespace

nlohmann::json landmarks_json(const Result& r, const Options& o) {
  nlohmann::json j;
  j["unit"] = "mm";
  j["frame"] = "patient";
  j["method"] = "pulmo-landmarks";
  j["stent_vertices"] = nlohmann::json::array();
  for (const auto& p : r.stent_vertices) j["stent_vertices"].push_back(mm3(p));
  j["commissures"] = nlohmann::json::array();
  for (const auto& p : r.commissures) j["commissures"].push_back(mm3(p));
  j["ring_plane"] = {{"point", mm3(r.ring_point)}, {"normal", unit3(r.ring_normal)}};
  j["conventions"] =
      "stent vertex 2k lies at the azimuth of commissure k, vertex 2k+1 at the middle of the sinus between "
      "commissures k and k+1; the order is right-handed about the ring normal (counter-clockwise seen from "
      "downstream), which points downstream (RVOT to pulmonary artery)";
  const auto& s = r.sinus;
  nlohmann::json sinus = {{"detected", s.detected},
                          {"criterion", s.criterion},
                          {"peak_lobe_ratio", round5(s.peak_lobe_ratio)},
                          {"peak_s_mm", round3(mm(s.s_peak))}};
  if (s.detected) {
    sinus["annulus"] = {{"s_mm", round3(mm(s.s_annulus))}, {"diameter_mm", round3(mm(s.d_annulus))}};
    sinus["widest"] = {{"s_mm", round3(mm(s.s_widest))}, {"diameter_mm", round3(mm(s.d_widest))}};
    sinus["sino_tubular_junction"] = {{"s_mm", round3(mm(s.s_stj))}, {"diameter_mm", round3(mm(s.d_stj))}};
    sinus["lobe_core_mm"] = {round3(mm(s.lobe_start)), round3(mm(s.lobe_end))};
    sinus["lobe_extent_mm"] = {round3(mm(s.extent_start)), round3(mm(s.extent_end))};
    sinus["rule"] = fmt::format(
        "widest: centre of the least-squares circle through (s, largest wall radius) over the lobe core (amplitude "
        ">= half its peak); extent: amplitude >= landmarks/lobe_fraction = {} of its peak; annulus and sino-tubular "
        "junction half the extent before and past the widest level",
        o.lobe_fraction);
  }
  j["sinus"] = sinus;
  j["ring"] = {{"s_mm", round3(mm(r.s_ring))},
               {"diameter_mm", round3(mm(r.ring_diameter))},
               {"rule", s.detected ? fmt::format("sino-tubular junction + landmarks/ring_offset = {} mm",
                                                 mm(o.ring_offset))
                                   : fmt::format("landmarks/ring_distance = {} inlet diameters", o.ring_distance)}};
  j["commissure_azimuths_deg"] = {round3(r.commissure_azimuths_deg[0]), round3(r.commissure_azimuths_deg[1]),
                                  round3(r.commissure_azimuths_deg[2])};
  j["azimuth_reference"] = unit3(r.reference);
  j["azimuth_meaning"] =
      "degrees, right-handed about ring_plane.normal, from azimuth_reference (the direction of the largest outlet, "
      "tag " + std::to_string(r.largest_outlet_tag) + ", projected into the ring plane)";
  j["commissure_method"] = r.commissure_method;
  // The diameter profile: summary and the sections every millimetre.
  double dmin = 1e30, dmax = 0;
  nlohmann::json s_mm = nlohmann::json::array(), d_mm = nlohmann::json::array(), lobe = nlohmann::json::array();
  double last_mm = -1;
  for (const auto& sec : r.profile) {
    if (!sec.valid || sec.s > r.s_ring + r.ring_diameter) continue;
    dmin = std::min(dmin, sec.diameter), dmax = std::max(dmax, sec.diameter);
    const double whole = std::round(mm(sec.s));  // the section nearest each whole millimetre
    if (whole != last_mm && std::abs(mm(sec.s) - whole) <= 0.5 * mm(o.step) + 1e-9) {
      s_mm.push_back(round3(mm(sec.s)));
      d_mm.push_back(round3(mm(sec.diameter)));
      lobe.push_back(round5(sec.lobe_ratio()));
      last_mm = whole;
    }
  }
  j["diameter_profile"] = {{"inlet_diameter_mm", round3(mm(r.inlet_diameter))},
                           {"ring_diameter_mm", round3(mm(r.ring_diameter))},
                           {"min_diameter_mm", round3(mm(dmin))},
                           {"max_diameter_mm", round3(mm(dmax))},
                           {"range", "inlet to one ring diameter past the ring plane"},
                           {"s_mm", s_mm},
                           {"diameter_mm", d_mm},
                           {"lobe_ratio", lobe}};
  j["centreline"] = {{"method", "CGAL 5.5 mean curvature flow skeleton, refined through section centroids"},
                     {"surface_triangles", r.input_triangles},
                     {"skeleton_triangles", r.skeleton_triangles},
                     {"skeleton_nodes", r.skeleton_nodes},
                     {"skeleton_s", round3(r.skeleton_s)},
                     {"sections", r.profile.size()}};
  return j;
}

std::string profile_csv(const Result& r) {
  std::string out = "s_mm,diameter_mm,valid,star,mean_radius_mm,lobe_mm,lobe_ratio,cx_mm,cy_mm,cz_mm,nx,ny,nz,rmin_mm,rmax_mm\n";
  for (const auto& s : r.profile)
    out += fmt::format("{:.4f},{:.4f},{},{},{:.4f},{:.4f},{:.5f},{:.4f},{:.4f},{:.4f},{:.6f},{:.6f},{:.6f},{:.4f},{:.4f}\n",
                       mm(s.s), mm(s.diameter), int(s.valid), int(s.star), mm(s.mean_radius), mm(s.lobe),
                       s.lobe_ratio(), mm(s.centroid.x()), mm(s.centroid.y()), mm(s.centroid.z()), s.normal.x(),
                       s.normal.y(), s.normal.z(), mm(s.min_radius), mm(s.max_radius));
  return out;
}

}  // namespace pulmo::landmarks
