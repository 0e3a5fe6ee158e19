#include "preprocess/surface/quality.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <unordered_set>

namespace pulmo::surface {

double triangle_quality(const TriMesh& m, int t) {
  const Tri& f = m.tris[t];
  const Vec3 &a = m.points[f[0]], &b = m.points[f[1]], &c = m.points[f[2]];
  const double l2 = (a - b).squaredNorm() + (b - c).squaredNorm() + (c - a).squaredNorm();
  return l2 > 0 ? 4 * std::sqrt(3.0) * triangle_area(m, t) / l2 : 0.0;
}

namespace {
struct Stats {
  double min = std::numeric_limits<double>::infinity(), max = -std::numeric_limits<double>::infinity(), sum = 0;
  long n = 0;
  void add(double x) {
    min = std::min(min, x);
    max = std::max(max, x);
    sum += x;
    ++n;
  }
  nlohmann::json json() const { return {{"min", min}, {"mean", n ? sum / n : 0.0}, {"max", max}}; }
};
}  // namespace

nlohmann::json quality_report(const TriMesh& m) {
  nlohmann::json r;
  r["unit"] = "m";
  r["triangles"] = m.tris.size();
  r["points"] = m.points.size();
  const int bins = 10;
  std::vector<long> counts(bins, 0);
  Stats q;
  for (size_t t = 0; t < m.tris.size(); ++t) {
    const double x = triangle_quality(m, static_cast<int>(t));
    q.add(x);
    counts[std::min(bins - 1, static_cast<int>(x * bins))]++;
  }
  std::vector<double> edges;
  for (int i = 0; i <= bins; ++i) edges.push_back(static_cast<double>(i) / bins);
  r["quality"] = q.json();
  r["quality"]["measure"] = "4 sqrt(3) area / sum of squared edge lengths (1 equilateral)";
  r["quality"]["histogram"] = {{"edges", edges}, {"counts", counts}};
  Stats len, ratio, target;
  long within = 0;
  std::unordered_set<std::uint64_t> seen;
  for (const Tri& f : m.tris)
    for (int k = 0; k < 3; ++k) {
      const int a = f[k], b = f[(k + 1) % 3];
      if (!seen.insert(edge_key(a, b)).second) continue;
      const double l = (m.points[a] - m.points[b]).norm();
      len.add(l);
      if (m.has_sizing()) {
        const double h = 0.5 * (m.sizing[a] + m.sizing[b]);
        ratio.add(l / h);
        within += (l / h >= 0.8 && l / h <= 4.0 / 3.0);
      }
    }
  r["edge_length"] = len.json();
  if (m.has_sizing()) {
    for (double h : m.sizing) target.add(h);
    r["target_edge_length"] = target.json();
    r["edge_length"]["ratio_to_target"] = ratio.json();
    r["edge_length"]["ratio_to_target"]["fraction_within_0.8_1.33"] =
        ratio.n ? static_cast<double>(within) / static_cast<double>(ratio.n) : 0.0;
  }
  return r;
}

}  // namespace pulmo::surface
