#include "solver/fsi/bc/time_signal.hpp"

#include <muParser.h>

#include <cmath>
#include <sstream>

#include <fmt/format.h>

#include "pipeline/params.hpp"

namespace pulmo::fsi::bc {
namespace {

bool parse_number(const std::string& s, double& v) {
  char* end = nullptr;
  v = std::strtod(s.c_str(), &end);
  return !s.empty() && end && *end == '\0';
}

std::unique_ptr<mu::Parser> make_parser(const std::string& expr, const std::string& where) {
  auto p = std::make_unique<mu::Parser>();
  p->DefineConst("pi", M_PI);
  try {
    p->SetExpr(expr);
  } catch (const mu::Parser::exception_type& e) {
    throw InputError(fmt::format("{}: '{}' is not a valid expression: {}", where, expr, e.GetMsg()));
  }
  return p;
}

double evaluate(mu::Parser& p, const std::string& expr, const std::string& where) {
  try {
    const double v = p.Eval();
    if (!std::isfinite(v)) throw InputError(fmt::format("{}: '{}' evaluates to {}", where, expr, v));
    return v;
  } catch (const mu::Parser::exception_type& e) {
    throw InputError(fmt::format("{}: cannot evaluate '{}': {}", where, expr, e.GetMsg()));
  }
}

}  // namespace

TimeSignal::TimeSignal(const std::string& spec, const Table* table, const std::string& where)
    : spec_(trim(spec)), where_(where), table_(table), t_(std::make_unique<double>(0.0)) {
  if (parse_number(spec_, value_)) {
    kind_ = Kind::constant;
  } else if (table && table->has(spec_) && spec_ != "t") {
    kind_ = Kind::column;
  } else {
    kind_ = Kind::expression;
    parser_ = make_parser(spec_, where);
    parser_->DefineVar("t", t_.get());
    try {
      parser_->Eval();
    } catch (const mu::Parser::exception_type& e) {
      throw InputError(fmt::format("{}: '{}' is neither a number, a column of {} nor an expression of t ({})",
                                   where, spec_, table ? "'" + table->source + "'" : "bc.csv (none given)",
                                   e.GetMsg()));
    }
  }
}
TimeSignal::~TimeSignal() = default;
TimeSignal::TimeSignal(TimeSignal&&) noexcept = default;
TimeSignal& TimeSignal::operator=(TimeSignal&&) noexcept = default;

double TimeSignal::operator()(double t) const {
  switch (kind_) {
    case Kind::constant:
      return value_;
    case Kind::column:
      return interpolate(*table_, spec_, t);
    case Kind::expression:
      *t_ = t;
      return evaluate(*parser_, spec_, where_);
  }
  return 0;
}

void TimeSignal::check_covers(double t0, double t1) const {
  if (kind_ != Kind::column) return;
  const auto& ts = table_->column("t");
  const double tol = 1e-9 * std::max(1.0, std::abs(t1));
  require_input(ts.front() <= t0 + tol && ts.back() >= t1 - tol,
                fmt::format("'{}': column '{}' ({}) covers [{}, {}] s but the run needs [{}, {}] s", table_->source,
                            spec_, where_, ts.front(), ts.back(), t0, t1));
}

VelocityExpression::VelocityExpression(const std::string& spec_xyz, const std::string& where)
    : vars_(std::make_unique<std::array<double, 4>>()) {
  std::vector<std::string> parts;
  std::stringstream ss(spec_xyz);
  std::string item;
  while (std::getline(ss, item, ',')) parts.push_back(trim(item));
  require_input(parts.size() == 3, fmt::format("{}: a velocity needs three expressions 'ux, uy, uz', got '{}'",
                                               where, spec_xyz));
  for (int d = 0; d < 3; ++d) {
    parsers_[d] = make_parser(parts[d], where);
    parsers_[d]->DefineVar("x", &(*vars_)[0]);
    parsers_[d]->DefineVar("y", &(*vars_)[1]);
    parsers_[d]->DefineVar("z", &(*vars_)[2]);
    parsers_[d]->DefineVar("t", &(*vars_)[3]);
    evaluate(*parsers_[d], parts[d], where);
  }
}
VelocityExpression::~VelocityExpression() = default;
VelocityExpression::VelocityExpression(VelocityExpression&&) noexcept = default;

Vec3 VelocityExpression::operator()(const Vec3& x, double t) const {
  *vars_ = {x[0], x[1], x[2], t};
  Vec3 u;
  for (int d = 0; d < 3; ++d) u[d] = evaluate(*parsers_[d], parsers_[d]->GetExpr(), "velocity expression");
  return u;
}

}  // namespace pulmo::fsi::bc
