#include "pipeline/schemas.hpp"

#include <cmath>

#include <fmt/format.h>
#include <vtkDataArray.h>
#include <vtkPointData.h>
#include <vtkPolyData.h>

#include "pipeline/errors.hpp"
#include "pipeline/table.hpp"

namespace pulmo::schema {

void check_bc_table(const Table& bc) {
  const auto& t = bc.column(bc_time);
  if (t.size() < 2) throw InputError(fmt::format("'{}' needs at least two time rows", bc.source));
  for (size_t i = 1; i < t.size(); ++i)
    if (!(t[i] > t[i - 1]))
      throw InputError(fmt::format("'{}': times are not increasing at row {} (t = {} after {})",
                                   bc.source, i + 1, t[i], t[i - 1]));
  for (const auto& c : bc.columns())
    for (size_t i = 0; i < bc.rows(); ++i)
      if (!std::isfinite(bc.column(c)[i]))
        throw InputError(fmt::format("'{}': column '{}' is not finite at row {}", bc.source, c, i + 1));
}

const std::vector<std::string>& monitor_required_columns() {
  static const std::vector<std::string> cols = {"t", "c", "dc_dt", "krylov_its", "step_s"};
  return cols;
}

void check_monitor_table(const Table& monitor) {
  for (const auto& c : monitor_required_columns()) monitor.column(c);
}

void check_valve_surface(vtkPolyData* valve, const std::string& file, bool need_g) {
  auto need = [&](const char* name, int comps) {
    vtkDataArray* a = valve->GetPointData()->GetArray(name);
    if (!a)
      throw InputError(fmt::format("valve '{}' has no point array '{}'", file, name));
    if (a->GetNumberOfComponents() != comps)
      throw InputError(fmt::format("valve '{}': array '{}' has {} components, expected {}", file,
                                   name, a->GetNumberOfComponents(), comps));
  };
  need(leaflet_id, 1);
  if (need_g) need(open_displacement, 3);
}

}  // namespace pulmo::schema
