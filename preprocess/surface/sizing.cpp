#include "preprocess/surface/sizing.hpp"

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
      break;
  }
  throw InternalError("position_sizing called for the array kind");
}

}  // namespace pulmo::surface
