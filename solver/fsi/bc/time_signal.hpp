// Boundary data as functions of time and space, as a parameter file writes them: a
// number, the name of a bc.csv column (linearly interpolated, pipeline/table.hpp), or a
// muparser expression of t (and x, y, z for velocities), as lifex users write them.
#pragma once
#include <memory>
#include <string>

#include "pipeline/table.hpp"
#include "solver/fsi/fsi_types.hpp"

namespace mu {
class Parser;
}

namespace pulmo::fsi::bc {

class TimeSignal {
 public:
  // `spec`: "1330", "p_out" (a column of `table`, which may be null) or "100*sin(pi*t)".
  // `where` names the parameter for messages.
  TimeSignal(const std::string& spec, const Table* table, const std::string& where);
  ~TimeSignal();
  TimeSignal(TimeSignal&&) noexcept;
  TimeSignal& operator=(TimeSignal&&) noexcept;
  double operator()(double t) const;
  // A column's time range must cover [t0, t1] (InputError otherwise); others always do.
  void check_covers(double t0, double t1) const;
  const std::string& spec() const { return spec_; }

 private:
  enum class Kind { constant, column, expression } kind_ = Kind::constant;
  std::string spec_, where_;
  double value_ = 0;
  const Table* table_ = nullptr;
  std::unique_ptr<mu::Parser> parser_;
  std::unique_ptr<double> t_;
};

// u(x, y, z, t) from three muparser expressions.
class VelocityExpression {
 public:
  VelocityExpression(const std::string& spec_xyz, const std::string& where);  // "ex, ey, ez"
  ~VelocityExpression();
  VelocityExpression(VelocityExpression&&) noexcept;
  Vec3 operator()(const Vec3& x, double t) const;

 private:
  std::array<std::unique_ptr<mu::Parser>, 3> parsers_;
  std::unique_ptr<std::array<double, 4>> vars_;  // x, y, z, t
};

}  // namespace pulmo::fsi::bc
