#include "pipeline/compare/compare.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <set>

#include <fmt/format.h>
#include <vtkAbstractArray.h>
#include <vtkCell.h>
#include <vtkCellData.h>
#include <vtkCellSizeFilter.h>
#include <vtkDataArray.h>
#include <vtkDataSet.h>
#include <vtkFieldData.h>
#include <vtkHausdorffDistancePointSetFilter.h>
#include <vtkMeshQuality.h>
#include <vtkPointData.h>
#include <vtkPolyData.h>
#include <vtkPointSet.h>
#include <vtkSmartPointer.h>
#include <vtkStringArray.h>
#include <vtkUnstructuredGrid.h>

#include "pipeline/atomic_file.hpp"
#include "pipeline/errors.hpp"
#include "pipeline/table.hpp"
#include "pipeline/tags.hpp"
#include "pipeline/vtk_io.hpp"
#include "pipeline/xdmf.hpp"

namespace pulmo::compare {
namespace {

// One named field, flattened: values row-major with `components` per tuple.
struct Field {
  std::vector<double> values;
  int components = 1;
  std::vector<std::string> strings;  // for string arrays
  bool is_string = false;
};
using Fields = std::map<std::string, Field>;

struct Tolerance {
  double abs = 0, rel = 0;
  bool exact = false;
};

Tolerance tolerance_for(const nlohmann::json& tol, const std::string& name, bool& found) {
  found = false;
  Tolerance t;
  if (!tol.contains("fields") || !tol["fields"].contains(name)) return t;
  found = true;
  const auto& f = tol["fields"][name];
  t.abs = f.value("abs", 0.0);
  t.rel = f.value("rel", 0.0);
  t.exact = f.value("exact", false);
  return t;
}

void add_arrays(Fields& out, vtkFieldData* data, const std::string& where) {
  if (!data) return;
  for (int i = 0; i < data->GetNumberOfArrays(); ++i) {
    vtkAbstractArray* a = data->GetAbstractArray(i);
    if (!a || !a->GetName()) continue;
    std::string name = a->GetName();
    if (out.count(name)) name = where + "/" + name;  // same name on points and cells
    Field f;
    f.components = a->GetNumberOfComponents();
    if (auto* s = vtkStringArray::SafeDownCast(a)) {
      f.is_string = true;
      for (vtkIdType k = 0; k < s->GetNumberOfValues(); ++k) f.strings.push_back(s->GetValue(k));
    } else if (auto* d = vtkDataArray::SafeDownCast(a)) {
      f.values.resize(static_cast<size_t>(d->GetNumberOfTuples() * f.components));
      for (vtkIdType k = 0; k < d->GetNumberOfTuples(); ++k)
        for (int c = 0; c < f.components; ++c)
          f.values[static_cast<size_t>(k * f.components + c)] = d->GetComponent(k, c);
    }
    out[name] = std::move(f);
  }
}

Fields fields_of(vtkDataSet* ds) {
  Fields out;
  Field pts;
  pts.components = 3;
  for (vtkIdType i = 0; i < ds->GetNumberOfPoints(); ++i) {
    double p[3];
    ds->GetPoint(i, p);
    pts.values.insert(pts.values.end(), p, p + 3);
  }
  out["Points"] = std::move(pts);
  add_arrays(out, ds->GetPointData(), "point");
  add_arrays(out, ds->GetCellData(), "cell");
  add_arrays(out, ds->GetFieldData(), "field");
  return out;
}

vtkSmartPointer<vtkDataSet> read_dataset(const std::string& path) {
  if (lowercase_extension(path) == ".vtu") return read_volume_mesh(path);
  return read_surface(path);
}

std::vector<double> stats(const Field& f) {
  // per component: min, max, mean
  std::vector<double> s;
  const size_t n = f.values.size() / std::max(1, f.components);
  for (int c = 0; c < f.components; ++c) {
    double lo = INFINITY, hi = -INFINITY, sum = 0;
    for (size_t i = 0; i < n; ++i) {
      const double v = f.values[i * f.components + c];
      lo = std::min(lo, v), hi = std::max(hi, v), sum += v;
    }
    s.insert(s.end(), {n ? lo : 0, n ? hi : 0, n ? sum / n : 0});
  }
  return s;
}

FieldReport compare_values(const std::string& name, const std::vector<double>& a,
                           const std::vector<double>& b, const Tolerance& t) {
  FieldReport r;
  r.name = name;
  if (a.size() != b.size()) {
    r.problem = fmt::format("{} values against {} expected", a.size(), b.size());
    return r;
  }
  r.compared = a.size();
  for (size_t i = 0; i < a.size(); ++i) {
    const double d = std::abs(a[i] - b[i]);
    const bool both_nan = std::isnan(a[i]) && std::isnan(b[i]);
    const bool pass = both_nan || (std::isfinite(d) && d <= t.abs + t.rel * std::abs(b[i]));
    if (!both_nan) {
      r.max_abs_diff = std::max(r.max_abs_diff, std::isfinite(d) ? d : INFINITY);
      if (b[i] != 0) r.max_rel_diff = std::max(r.max_rel_diff, d / std::abs(b[i]));
    }
    if (!pass) ++r.off;
  }
  return r;
}

void compare_field_maps(Report& rep, const Fields& a, const Fields& b, const nlohmann::json& tol,
                        bool by_statistics) {
  std::set<std::string> names;
  for (const auto& [n, f] : a) names.insert(n);
  for (const auto& [n, f] : b) names.insert(n);
  for (const auto& name : names) {
    FieldReport r;
    r.name = name;
    bool has_tol = false;
    const Tolerance t = tolerance_for(tol, name, has_tol);
    if (!has_tol) {
      r.problem = "no tolerance for this field in the tolerance file";
    } else if (!a.count(name)) {
      r.problem = "missing from the actual output";
    } else if (!b.count(name)) {
      r.problem = "not in the expected output";
    } else {
      const Field& fa = a.at(name);
      const Field& fb = b.at(name);
      if (fa.is_string || fb.is_string) {
        r.compared = std::max(fa.strings.size(), fb.strings.size());
        if (fa.strings != fb.strings) r.off = 1, r.problem = "text values differ";
      } else if (fa.components != fb.components) {
        r.problem = fmt::format("{} components against {} expected", fa.components, fb.components);
      } else if (by_statistics && !t.exact) {
        r = compare_values(name + " (min/max/mean)", stats(fa), stats(fb), t);
      } else {
        r = compare_values(name, fa.values, fb.values, t);
      }
    }
    rep.fields.push_back(r);
  }
}

double total_measure(vtkDataSet* ds, int dimension) {
  auto f = vtkSmartPointer<vtkCellSizeFilter>::New();
  f->SetInputData(ds);
  f->SetComputeVertexCount(false);
  f->SetComputeLength(false);
  f->SetComputeArea(dimension == 2);
  f->SetComputeVolume(dimension == 3);
  f->Update();
  vtkDataArray* a = vtkDataSet::SafeDownCast(f->GetOutput())
                        ->GetCellData()->GetArray(dimension == 2 ? "Area" : "Volume");
  double sum = 0;
  for (vtkIdType i = 0; a && i < a->GetNumberOfTuples(); ++i)
    if (ds->GetCell(i)->GetCellDimension() == dimension) sum += a->GetTuple1(i);
  return sum;
}

double min_quality(vtkDataSet* ds) {
  auto q = vtkSmartPointer<vtkMeshQuality>::New();
  q->SetInputData(ds);
  q->SetTriangleQualityMeasureToScaledJacobian();
  q->SetQuadQualityMeasureToScaledJacobian();
  q->SetTetQualityMeasureToScaledJacobian();
  q->SetHexQualityMeasureToScaledJacobian();
  q->Update();
  vtkDataArray* a = vtkDataSet::SafeDownCast(q->GetOutput())->GetCellData()->GetArray("Quality");
  double lo = INFINITY;
  for (vtkIdType i = 0; a && i < a->GetNumberOfTuples(); ++i) lo = std::min(lo, a->GetTuple1(i));
  return lo;
}

std::set<int> tag_set(vtkDataSet* ds) {
  std::set<int> tags;
  vtkDataArray* a = ds->GetCellData()->GetArray(cell_entity_ids);
  for (vtkIdType i = 0; a && i < a->GetNumberOfTuples(); ++i) tags.insert(static_cast<int>(a->GetTuple1(i)));
  return tags;
}

void compare_exact_topology(Report& rep, vtkDataSet* a, vtkDataSet* b) {
  if (a->GetNumberOfPoints() != b->GetNumberOfPoints())
    rep.topology_problems.push_back(fmt::format("{} points against {} expected",
                                                a->GetNumberOfPoints(), b->GetNumberOfPoints()));
  if (a->GetNumberOfCells() != b->GetNumberOfCells()) {
    rep.topology_problems.push_back(fmt::format("{} cells against {} expected",
                                                a->GetNumberOfCells(), b->GetNumberOfCells()));
    return;
  }
  size_t differing = 0;
  for (vtkIdType c = 0; c < a->GetNumberOfCells(); ++c) {
    vtkCell* ca = a->GetCell(c);
    vtkCell* cb = b->GetCell(c);
    bool same = ca->GetCellType() == cb->GetCellType() && ca->GetNumberOfPoints() == cb->GetNumberOfPoints();
    for (vtkIdType k = 0; same && k < ca->GetNumberOfPoints(); ++k)
      same = ca->GetPointId(k) == cb->GetPointId(k);
    if (!same) ++differing;
  }
  if (differing)
    rep.topology_problems.push_back(fmt::format("{} cells differ in type or connectivity", differing));
}

// Symmetric Hausdorff distance between two point sets, each point to the other's cells
// (VTK's filter: the largest distance from a point of one to the surface of the other).
double hausdorff_distance(vtkDataSet* a, vtkDataSet* b) {
  auto pa = vtkPointSet::SafeDownCast(a), pb = vtkPointSet::SafeDownCast(b);
  if (!pa || !pb) throw InputError("hausdorff_abs needs point sets (.vtp, .vtu)");
  auto filter = vtkSmartPointer<vtkHausdorffDistancePointSetFilter>::New();
  filter->SetInputData(0, pa);
  filter->SetInputData(1, pb);
  filter->SetTargetDistanceMethodToPointToCell();
  filter->Update();
  return filter->GetHausdorffDistance();
}

void compare_invariants(Report& rep, vtkDataSet* a, vtkDataSet* b, const nlohmann::json& inv) {
  const double pct = inv.value("count_percent", 0.0);
  auto count_check = [&](const char* what, double na, double nb) {
    if (std::abs(na - nb) > pct / 100.0 * nb)
      rep.topology_problems.push_back(fmt::format("{} {} against {} expected: beyond {}%", na, what, nb, pct));
  };
  count_check("points", a->GetNumberOfPoints(), b->GetNumberOfPoints());
  count_check("cells", a->GetNumberOfCells(), b->GetNumberOfCells());
  for (int dim : {2, 3}) {
    const char* key = dim == 2 ? "area_rel" : "volume_rel";
    if (!inv.contains(key)) continue;
    const double ma = total_measure(a, dim), mb = total_measure(b, dim);
    if (std::abs(ma - mb) > inv[key].get<double>() * std::abs(mb))
      rep.topology_problems.push_back(fmt::format("total {} {:.10g} against {:.10g} expected",
                                                  dim == 2 ? "area" : "volume", ma, mb));
  }
  if (inv.contains("hausdorff_abs")) {
    const double d = hausdorff_distance(a, b), tol = inv["hausdorff_abs"].get<double>();
    rep.notes.push_back(fmt::format("Hausdorff distance to the expected surface {:.3g} (tolerance {:.3g})", d, tol));
    if (!(d <= tol))
      rep.topology_problems.push_back(fmt::format("Hausdorff distance {:.4g} to the expected surface, beyond {:.4g}", d, tol));
  }
  if (inv.contains("quality_abs")) {
    const double qa = min_quality(a), qb = min_quality(b);
    if (qa < qb - inv["quality_abs"].get<double>())
      rep.topology_problems.push_back(fmt::format("minimum scaled Jacobian {:.4g} below the expected {:.4g}", qa, qb));
  }
  if (inv.value("cell_entity_ids", false) && tag_set(a) != tag_set(b))
    rep.topology_problems.push_back(fmt::format("CellEntityIds {{{}}} against {{{}}} expected",
                                                fmt::join(tag_set(a), ","), fmt::join(tag_set(b), ",")));
}

Fields fields_of_table(const Table& t) {
  Fields out;
  for (const auto& c : t.columns()) out[c].values = t.column(c);
  return out;
}

Fields fields_of_h5(const std::string& path) {
  Fields out;
  for (const auto& name : h5_dataset_names(path)) {
    std::vector<unsigned long long> dims;
    Field f;
    f.values = h5_read_doubles(path, name, &dims);
    f.components = dims.size() >= 2 ? static_cast<int>(dims.back()) : 1;
    out[name.substr(1)] = std::move(f);
  }
  return out;
}

}  // namespace

bool Report::ok() const {
  if (!topology_problems.empty()) return false;
  return std::all_of(fields.begin(), fields.end(), [](const FieldReport& f) { return f.ok(); });
}

std::string Report::text() const {
  std::string out;
  for (const auto& n : notes) out += "  note: " + n + "\n";
  for (const auto& p : topology_problems) out += "  topology: " + p + "\n";
  for (const auto& f : fields) {
    const char* verdict = f.ok() ? "ok  " : "FAIL";
    out += fmt::format("  {} {}: {} of {} values off, max abs diff {:.3g}, max rel diff {:.3g}{}\n",
                       verdict, f.name, f.off, f.compared, f.max_abs_diff, f.max_rel_diff,
                       f.problem.empty() ? "" : " (" + f.problem + ")");
  }
  return out;
}

nlohmann::json read_tolerances(const std::string& path) {
  const std::string text = read_text_file(path);
  try {
    auto j = nlohmann::json::parse(text);
    const std::string topo = j.value("topology", "exact");
    if (topo != "exact" && topo != "invariants" && topo != "none")
      throw InputError(fmt::format("tolerance file '{}': topology '{}' is not exact, invariants or none", path, topo));
    return j;
  } catch (const nlohmann::json::exception& e) {
    throw InputError(fmt::format("tolerance file '{}' is not valid JSON: {}", path, e.what()));
  }
}

Report compare_files(const std::string& actual, const std::string& expected,
                     const nlohmann::json& tol) {
  const std::string ext = lowercase_extension(expected);
  if (lowercase_extension(actual) != ext)
    throw InputError(fmt::format("cannot compare '{}' with '{}': different formats", actual, expected));
  Report rep;
  const std::string topology = tol.value("topology", "exact");
  if (ext == ".csv") {
    const Table a = read_csv(actual, true), b = read_csv(expected, true);
    if (a.rows() != b.rows() && topology != "none")
      rep.topology_problems.push_back(fmt::format("{} rows against {} expected", a.rows(), b.rows()));
    compare_field_maps(rep, fields_of_table(a), fields_of_table(b), tol, topology == "invariants");
  } else if (ext == ".h5") {
    compare_field_maps(rep, fields_of_h5(actual), fields_of_h5(expected), tol, topology == "invariants");
  } else if (ext == ".vtu" || ext == ".vtp") {
    auto a = read_dataset(actual);
    auto b = read_dataset(expected);
    if (topology == "exact") compare_exact_topology(rep, a, b);
    if (topology == "invariants")
      compare_invariants(rep, a, b, tol.value("invariants", nlohmann::json::object()));
    compare_field_maps(rep, fields_of(a), fields_of(b), tol, topology != "exact");
  } else {
    throw InputError(fmt::format("cannot compare '{}': unknown format '{}' (.vtu, .vtp, .csv, .h5)", expected, ext));
  }
  return rep;
}

}  // namespace pulmo::compare
