// The tetrahedron-to-hexahedra split. vmtk's script merged the new points by printing
// coordinates to ten digits (model-notes 6); here each new point belongs to a key: the
// sorted vertex ids of the edge (midpoint) or face (centroid) it sits on.
#include <algorithm>
#include <array>
#include <cmath>
#include <unordered_map>

#include <fmt/format.h>
#include <vtkCellData.h>
#include <vtkCellType.h>
#include <vtkFieldData.h>
#include <vtkIdList.h>
#include <vtkPoints.h>
#include <vtkUnstructuredGrid.h>

#include "pipeline/errors.hpp"
#include "pipeline/face_key.hpp"
#include "pipeline/log.hpp"
#include "pipeline/tags.hpp"
#include "preprocess/tet2hex/tet2hex.hpp"

namespace pulmo::tet2hex {
namespace {

double signed_volume6(const double* a, const double* b, const double* c, const double* d) {
  double u[3], v[3], w[3];
  for (int k = 0; k < 3; ++k) u[k] = b[k] - a[k], v[k] = c[k] - a[k], w[k] = d[k] - a[k];
  return u[0] * (v[1] * w[2] - v[2] * w[1]) - u[1] * (v[0] * w[2] - v[2] * w[0]) +
         u[2] * (v[0] * w[1] - v[1] * w[0]);
}

// The new points: the tetrahedra's vertices keep their ids (compacted), then one point per
// edge, per face and per tetrahedron, each created the first time its key is seen.
class PointBuilder {
 public:
  explicit PointBuilder(vtkPoints* input) : input_(input) {
    points_->SetDataTypeToDouble();
    vertex_.assign(static_cast<size_t>(input->GetNumberOfPoints()), -1);
  }
  vtkIdType vertex(vtkIdType v) {
    if (vertex_[v] < 0) vertex_[v] = points_->InsertNextPoint(input_->GetPoint(v));
    return vertex_[v];
  }
  vtkIdType edge(vtkIdType a, vtkIdType b) {
    const auto key = a < b ? std::make_pair(a, b) : std::make_pair(b, a);
    const uint64_t k = static_cast<uint64_t>(key.first) * static_cast<uint64_t>(vertex_.size()) +
                       static_cast<uint64_t>(key.second);
    auto [it, fresh] = edges_.try_emplace(k, -1);
    if (fresh) it->second = mean_of({a, b});
    return it->second;
  }
  vtkIdType face(vtkIdType a, vtkIdType b, vtkIdType c) {
    auto [it, fresh] = faces_.try_emplace(face_key(a, b, c), -1);
    if (fresh) it->second = mean_of({a, b, c});
    return it->second;
  }
  vtkIdType centroid(vtkIdType a, vtkIdType b, vtkIdType c, vtkIdType d) { return mean_of({a, b, c, d}); }
  vtkPoints* points() { return points_; }

 private:
  vtkIdType mean_of(std::initializer_list<vtkIdType> ids) {
    double x[3] = {0, 0, 0};
    for (vtkIdType i : ids) {
      double p[3];
      input_->GetPoint(i, p);
      for (int k = 0; k < 3; ++k) x[k] += p[k];
    }
    for (double& v : x) v /= static_cast<double>(ids.size());
    return points_->InsertNextPoint(x);
  }
  vtkPoints* input_;
  vtkSmartPointer<vtkPoints> points_ = vtkSmartPointer<vtkPoints>::New();
  std::vector<vtkIdType> vertex_;
  std::unordered_map<uint64_t, vtkIdType> edges_;
  std::unordered_map<FaceKey, vtkIdType, FaceKeyHash> faces_;
};

struct InputCells {
  std::vector<std::array<vtkIdType, 4>> tets;      // positively oriented
  std::vector<std::array<vtkIdType, 3>> triangles;
  std::vector<int> triangle_tags;
};

InputCells read_cells(vtkUnstructuredGrid* grid, const std::string& file) {
  const std::vector<int> tags = read_cell_tags(grid, file);
  InputCells in;
  std::map<std::string, long> other;  // cell type name -> count
  long tagged_tets = 0, untagged_triangles = 0;
  vtkPoints* pts = grid->GetPoints();
  auto ids = vtkSmartPointer<vtkIdList>::New();
  for (vtkIdType c = 0; c < grid->GetNumberOfCells(); ++c) {
    const int type = grid->GetCellType(c);
    grid->GetCellPoints(c, ids);
    if (type == VTK_TETRA) {
      std::array<vtkIdType, 4> v{ids->GetId(0), ids->GetId(1), ids->GetId(2), ids->GetId(3)};
      double x[4][3];
      for (int k = 0; k < 4; ++k) pts->GetPoint(v[k], x[k]);
      const double vol6 = signed_volume6(x[0], x[1], x[2], x[3]);
      if (!(std::abs(vol6) > 0))
        throw InputError(fmt::format("'{}': tetrahedron {} is flat (zero volume): it cannot be split "
                                     "into valid hexahedra", file, c));
      if (vol6 < 0) std::swap(v[2], v[3]);
      in.tets.push_back(v);
      if (tags[c] != tag_volume) tagged_tets++;
    } else if (type == VTK_TRIANGLE) {
      in.triangles.push_back({ids->GetId(0), ids->GetId(1), ids->GetId(2)});
      in.triangle_tags.push_back(tags[c]);
      if (tags[c] < tag_wall) untagged_triangles++;
    } else {
      other[vtkCellTypes::GetClassNameFromTypeId(type)]++;
    }
  }
  if (!other.empty()) {
    std::string list;
    for (const auto& [name, n] : other) list += fmt::format("{}{} {}", list.empty() ? "" : ", ", n, name);
    throw InputError(fmt::format("'{}' is not a tetrahedral mesh: besides {} tetrahedra and {} "
                                 "triangles it holds {} (pulmo-tet2hex splits pulmo-tetmesh's output)",
                                 file, in.tets.size(), in.triangles.size(), list));
  }
  require_input(!in.tets.empty(), fmt::format("'{}' holds no tetrahedra", file));
  require_input(tagged_tets == 0, fmt::format("'{}': {} tetrahedra carry a CellEntityIds other than 0",
                                              file, tagged_tets));
  require_input(untagged_triangles == 0,
                fmt::format("'{}': {} boundary triangles carry no boundary tag (CellEntityIds >= 1)",
                            file, untagged_triangles));
  return in;
}

// Even permutations of (0, 1, 2, 3) that start with each vertex: the hexahedron at
// vertex a of a positive tetrahedron (a, b, c, d) is then positive too.
constexpr int kPermutations[4][4] = {{0, 1, 2, 3}, {1, 0, 3, 2}, {2, 0, 1, 3}, {3, 0, 2, 1}};

}  // namespace

vtkSmartPointer<vtkUnstructuredGrid> split_tets_to_hexes(vtkUnstructuredGrid* tets,
                                                         const std::string& file) {
  require_input(tets->GetPoints() != nullptr, fmt::format("'{}' has no points", file));
  InputCells in = read_cells(tets, file);
  PointBuilder pb(tets->GetPoints());
  auto out = vtkSmartPointer<vtkUnstructuredGrid>::New();
  out->Allocate(static_cast<vtkIdType>(4 * in.tets.size() + 3 * in.triangles.size()));
  // The vertex opposite each boundary face, to orient the quads outward.
  std::unordered_map<FaceKey, vtkIdType, FaceKeyHash> behind;
  for (const auto& t : in.triangles) behind[face_key(t[0], t[1], t[2])] = -1;

  log::Progress progress("splitting tetrahedra", static_cast<long>(in.tets.size()));
  for (const auto& tet : in.tets) {
    for (vtkIdType v : tet) pb.vertex(v);
    const vtkIdType centre = pb.centroid(tet[0], tet[1], tet[2], tet[3]);
    for (const auto& perm : kPermutations) {
      const vtkIdType a = tet[perm[0]], b = tet[perm[1]], c = tet[perm[2]], d = tet[perm[3]];
      const vtkIdType hex[8] = {pb.vertex(a),     pb.edge(a, b),    pb.face(a, b, c), pb.edge(a, c),
                                pb.edge(a, d),    pb.face(a, b, d), centre,           pb.face(a, c, d)};
      out->InsertNextCell(VTK_HEXAHEDRON, 8, hex);
    }
    for (int k = 0; k < 4; ++k) {
      auto it = behind.find(face_key(tet[(k + 1) % 4], tet[(k + 2) % 4], tet[(k + 3) % 4]));
      if (it != behind.end()) it->second = tet[k];
    }
    progress.step();
  }
  progress.finish();

  std::vector<int> tags(4 * in.tets.size(), tag_volume);
  vtkPoints* pts = tets->GetPoints();
  for (size_t f = 0; f < in.triangles.size(); ++f) {
    auto t = in.triangles[f];
    const vtkIdType opposite = behind.at(face_key(t[0], t[1], t[2]));
    if (opposite < 0)
      throw InputError(fmt::format("'{}': boundary triangle ({}, {}, {}) is not a face of any "
                                   "tetrahedron", file, t[0], t[1], t[2]));
    double x[4][3];
    pts->GetPoint(t[0], x[0]), pts->GetPoint(t[1], x[1]), pts->GetPoint(t[2], x[2]);
    pts->GetPoint(opposite, x[3]);
    // Outward: the tetrahedron behind lies on the negative side of (a, b, c).
    if (signed_volume6(x[0], x[1], x[2], x[3]) > 0) std::swap(t[1], t[2]);
    const vtkIdType centre = pb.face(t[0], t[1], t[2]);  // shared with the hexahedra
    for (int k = 0; k < 3; ++k) {
      const vtkIdType a = t[k], b = t[(k + 1) % 3], c = t[(k + 2) % 3];
      const vtkIdType quad[4] = {pb.vertex(a), pb.edge(a, b), centre, pb.edge(c, a)};
      out->InsertNextCell(VTK_QUAD, 4, quad);
      tags.push_back(in.triangle_tags[f]);
    }
  }
  out->SetPoints(pb.points());
  set_cell_tags(out, tags);
  // LengthUnit, BoundaryNames and any other field data travel unchanged.
  out->GetFieldData()->ShallowCopy(tets->GetFieldData());
  return out;
}

}  // namespace pulmo::tet2hex
