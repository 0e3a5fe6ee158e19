#include "preprocess/surface/sizing.hpp"

#include <array>
#include <cmath>
#include <memory>

#include <fmt/format.h>
#include <muParser.h>

#include "pipeline/errors.hpp"

namespace pulmo::surface {

double valve_distance_length(const ValveSizing& s, const Vec3& x) {
  const double d = std::abs(s.normal.normalized().dot(x - s.point));
  if (d <= s.fine_half_width) return s.h_valve;
  const double f = s.ramp > 0 ? std::min(1.0, (d - s.fine_half_width) / s.ramp) : 1.0;
  return s.h_valve + (s.h_far - s.h_valve) * f;
}

namespace {

// G(z) = integral from 0 to z of h(|zeta|)^-3 d zeta (odd in z).
double inverse_cube_antiderivative(const ValveSizing& s, double z) {
  const double d = std::abs(z), w = s.fine_half_width;
  const double hv3 = s.h_valve * s.h_valve * s.h_valve, hf3 = s.h_far * s.h_far * s.h_far;
  double g = std::min(d, w) / hv3;
  if (d > w && s.ramp > 0) {
    const double t = std::min(d - w, s.ramp);
    const double slope = (s.h_far - s.h_valve) / s.ramp;
    const double h = s.h_valve + slope * t;
    // integral of (h_v + slope t)^-3 dt
    g += slope != 0 ? (1.0 / (s.h_valve * s.h_valve) - 1.0 / (h * h)) / (2.0 * slope) : t / hv3;
  }
  if (d > w + s.ramp) g += (d - w - s.ramp) / hf3;
  return z < 0 ? -g : g;
}

}  // namespace

double inverse_cube_volume_integral(const TriMesh& m, const ValveSizing& s) {
  const Vec3 n = s.normal.normalized();
  // Three-point (edge midpoint) rule per triangle: exact for quadratic G, and G is
  // linear or smooth on the scale of one triangle.
  double sum = 0;
  for (size_t t = 0; t < m.tris.size(); ++t) {
    const auto& tri = m.tris[t];
    const Vec3 a = m.points[tri[0]], b = m.points[tri[1]], c = m.points[tri[2]];
    const Vec3 area_normal = 0.5 * (b - a).cross(c - a);
    double g = 0;
    const std::array<Vec3, 3> midpoints = {Vec3(0.5 * (a + b)), Vec3(0.5 * (b + c)), Vec3(0.5 * (c + a))};
    for (const Vec3& x : midpoints) g += inverse_cube_antiderivative(s, n.dot(x - s.point)) / 3.0;
    sum += g * n.dot(area_normal);
  }
  return sum;
}

double predicted_hexahedra(const TriMesh& closed, const ValveSizing& s) {
  return kHexahedraPerInverseCube * inverse_cube_volume_integral(closed, s);
}

namespace {

// muparser holds pointers to its variables: keep them together, one parser per field.
struct ExpressionField {
  mu::Parser parser;
  double x = 0, y = 0, z = 0;
  double operator()(const Vec3& p) {
    x = p.x(), y = p.y(), z = p.z();
    return parser.Eval();
  }
};

}  // namespace

std::function<double(const Vec3&)> position_sizing(const SizingSpec& spec, const Vec3& probe) {
  switch (spec.kind) {
    case SizingKind::constant: {
      const double h = spec.h;
      return [h](const Vec3&) { return h; };
    }
    case SizingKind::valve_distance: {
      const ValveSizing s = spec.valve;
      require_input(s.normal.norm() > 0, "remesh/valve_normal must not be zero");
      return [s](const Vec3& x) { return valve_distance_length(s, x); };
    }
    case SizingKind::expression: {
      auto field = std::make_shared<ExpressionField>();
      try {
        field->parser.DefineVar("x", &field->x);
        field->parser.DefineVar("y", &field->y);
        field->parser.DefineVar("z", &field->z);
        field->parser.SetExpr(spec.expression);
        const double h = (*field)(probe);
        require_input(std::isfinite(h) && h > 0,
                      fmt::format("remesh/expression '{}' gives {} m at the first point: an edge length must be positive",
                                  spec.expression, h));
      } catch (const mu::Parser::exception_type& e) {
        throw InputError(fmt::format("remesh/expression '{}' does not parse: {}", spec.expression, e.GetMsg()));
      }
      return [field](const Vec3& x) { return (*field)(x); };
    }
    case SizingKind::array:
    case SizingKind::radius:
      break;
  }
  throw InternalError("position_sizing called for a per-point kind (array, radius)");
}

}  // namespace pulmo::surface
