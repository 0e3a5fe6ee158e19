#include "solver/fsi/mesh/partition.hpp"

#include <petscmat.h>

#include <algorithm>
#include <map>
#include <unordered_map>

#include <fmt/format.h>

namespace pulmo::fsi::mesh {
namespace {

// The 6 faces of a VTK hexahedron, as local node numbers.
constexpr int hex_faces[6][4] = {{0, 3, 2, 1}, {4, 5, 6, 7}, {0, 1, 5, 4},
                                 {1, 2, 6, 5}, {2, 3, 7, 6}, {3, 0, 4, 7}};

struct FaceKey {
  std::array<GlobalIndex, 4> n;
  bool operator==(const FaceKey& o) const { return n == o.n; }
};
struct FaceHash {
  size_t operator()(const FaceKey& k) const {
    size_t h = 1469598103934665603ull;
    for (auto v : k.n) h = (h ^ static_cast<size_t>(v)) * 1099511628211ull;
    return h;
  }
};

void check_petsc(PetscErrorCode ierr, const char* what) {
  if (ierr) throw InternalError(fmt::format("pulmo-fsi: PETSc failed in {} (error {})", what, static_cast<int>(ierr)));
}

}  // namespace

void dual_graph(const HexMesh& mesh, std::vector<GlobalIndex>& offsets, std::vector<GlobalIndex>& adjacency) {
  std::unordered_map<FaceKey, GlobalIndex, FaceHash> first;
  first.reserve(mesh.hexes.size() * 4);
  std::vector<std::vector<GlobalIndex>> nb(mesh.hexes.size());
  for (GlobalIndex c = 0; c < mesh.n_cells(); ++c)
    for (const auto& f : hex_faces) {
      FaceKey k{{mesh.hexes[c][f[0]], mesh.hexes[c][f[1]], mesh.hexes[c][f[2]], mesh.hexes[c][f[3]]}};
      std::sort(k.n.begin(), k.n.end());
      auto [it, inserted] = first.emplace(k, c);
      if (!inserted) {
        nb[c].push_back(it->second);
        nb[it->second].push_back(c);
      }
    }
  offsets.assign(1, 0);
  adjacency.clear();
  for (auto& row : nb) {
    std::sort(row.begin(), row.end());
    adjacency.insert(adjacency.end(), row.begin(), row.end());
    offsets.push_back(static_cast<GlobalIndex>(adjacency.size()));
  }
}

std::vector<int> partition_cells(MPI_Comm comm, const HexMesh& mesh) {
  int size = 1, rank = 0;
  MPI_Comm_size(comm, &size);
  MPI_Comm_rank(comm, &rank);
  const GlobalIndex n = mesh.n_cells();
  std::vector<int> part(n, 0);
  if (size == 1) return part;
  std::vector<GlobalIndex> offsets, adjacency;
  dual_graph(mesh, offsets, adjacency);
  // Each rank hands the partitioner a contiguous block of rows of the dual graph.
  const GlobalIndex begin = n * rank / size, end = n * (rank + 1) / size;
  const PetscInt local_rows = to_petsc<PetscInt>(end - begin);
  PetscInt *ia = nullptr, *ja = nullptr;
  check_petsc(PetscMalloc1(local_rows + 1, &ia), "PetscMalloc1");
  const GlobalIndex nnz = offsets[end] - offsets[begin];
  check_petsc(PetscMalloc1(std::max<GlobalIndex>(nnz, 1), &ja), "PetscMalloc1");
  for (GlobalIndex r = begin; r <= end; ++r) ia[r - begin] = to_petsc<PetscInt>(offsets[r] - offsets[begin]);
  for (GlobalIndex k = 0; k < nnz; ++k) ja[k] = to_petsc<PetscInt>(adjacency[offsets[begin] + k]);
  Mat adj;
  check_petsc(MatCreateMPIAdj(comm, local_rows, to_petsc<PetscInt>(n), ia, ja, nullptr, &adj), "MatCreateMPIAdj");
  MatPartitioning mp;
  check_petsc(MatPartitioningCreate(comm, &mp), "MatPartitioningCreate");
  check_petsc(MatPartitioningSetAdjacency(mp, adj), "MatPartitioningSetAdjacency");
  check_petsc(MatPartitioningSetType(mp, MATPARTITIONINGPTSCOTCH), "MatPartitioningSetType");
  check_petsc(MatPartitioningSetFromOptions(mp), "MatPartitioningSetFromOptions");
  IS is_part, is_all;
  check_petsc(MatPartitioningApply(mp, &is_part), "MatPartitioningApply");
  check_petsc(ISAllGather(is_part, &is_all), "ISAllGather");
  const PetscInt* p = nullptr;
  check_petsc(ISGetIndices(is_all, &p), "ISGetIndices");
  for (GlobalIndex c = 0; c < n; ++c) part[c] = static_cast<int>(p[c]);
  check_petsc(ISRestoreIndices(is_all, &p), "ISRestoreIndices");
  ISDestroy(&is_all);
  ISDestroy(&is_part);
  MatPartitioningDestroy(&mp);
  MatDestroy(&adj);
  // A rank without cells would hold no nodes and break the ownership rule.
  std::vector<GlobalIndex> count(size, 0);
  for (int r : part) ++count[r];
  for (int r = 0; r < size; ++r)
    if (count[r] == 0)
      throw InputError(fmt::format("{}: the partitioner left rank {} without cells ({} cells for {} ranks); "
                                   "run on fewer ranks",
                                   mesh.source, r, n, size));
  return part;
}

LocalMesh distribute(MPI_Comm comm, const HexMesh& mesh, const std::vector<int>& cell_rank) {
  LocalMesh lm;
  MPI_Comm_rank(comm, &lm.rank);
  MPI_Comm_size(comm, &lm.size);
  const GlobalIndex nn = mesh.n_nodes();
  lm.n_global_nodes = nn;
  // Owner of a node: the lowest rank among its cells. Nodes in no cell go to rank 0.
  std::vector<int> owner(nn, std::numeric_limits<int>::max());
  for (GlobalIndex c = 0; c < mesh.n_cells(); ++c)
    for (auto n : mesh.hexes[c]) owner[n] = std::min(owner[n], cell_rank[c]);
  for (auto& o : owner)
    if (o == std::numeric_limits<int>::max()) o = 0;
  lm.owned_per_rank.assign(lm.size, 0);
  for (auto o : owner) ++lm.owned_per_rank[o];
  std::vector<GlobalIndex> rank_offset(lm.size + 1, 0);
  for (int r = 0; r < lm.size; ++r) rank_offset[r + 1] = rank_offset[r] + lm.owned_per_rank[r];
  std::vector<GlobalIndex> global_of(nn);
  {
    std::vector<GlobalIndex> next(rank_offset.begin(), rank_offset.end() - 1);
    for (GlobalIndex i = 0; i < nn; ++i) global_of[i] = next[owner[i]]++;
  }
  lm.owned_offset = rank_offset[lm.rank];
  // Local nodes: owned, then ghosts sorted by global number.
  std::vector<LocalIndex> local_of(nn, -1);
  for (GlobalIndex i = 0; i < nn; ++i)
    if (owner[i] == lm.rank) {
      local_of[i] = static_cast<LocalIndex>(lm.input_id.size());
      lm.input_id.push_back(i);
    }
  lm.n_owned = static_cast<LocalIndex>(lm.input_id.size());
  std::vector<GlobalIndex> ghosts;
  for (GlobalIndex c = 0; c < mesh.n_cells(); ++c) {
    if (cell_rank[c] != lm.rank) continue;
    lm.cells_input.push_back(c);
    for (auto n : mesh.hexes[c])
      if (owner[n] != lm.rank && local_of[n] == -1) {
        local_of[n] = -2;  // seen
        ghosts.push_back(n);
      }
  }
  std::sort(ghosts.begin(), ghosts.end(), [&](GlobalIndex a, GlobalIndex b) { return global_of[a] < global_of[b]; });
  for (auto g : ghosts) {
    local_of[g] = static_cast<LocalIndex>(lm.input_id.size());
    lm.input_id.push_back(g);
  }
  for (auto i : lm.input_id) {
    lm.global_id.push_back(global_of[i]);
    lm.points.push_back(mesh.points[i]);
  }
  for (auto c : lm.cells_input) {
    std::array<LocalIndex, nodes_per_hex> h;
    for (int a = 0; a < nodes_per_hex; ++a) h[a] = local_of[mesh.hexes[c][a]];
    lm.cells.push_back(h);
  }
  for (const auto& f : mesh.faces) {
    if (cell_rank[f.cell] != lm.rank) continue;
    LocalMesh::Face lf;
    for (int a = 0; a < nodes_per_quad; ++a) lf.nodes[a] = local_of[f.nodes[a]];
    lf.tag = f.tag;
    lm.faces.push_back(lf);
  }
  // Preallocation: the block row of an owned node couples to every node of its cells.
  const auto nc = node_to_cells(mesh);
  lm.diagonal_blocks.assign(lm.n_owned, 0);
  lm.off_diagonal_blocks.assign(lm.n_owned, 0);
  std::vector<GlobalIndex> neighbours;
  for (LocalIndex l = 0; l < lm.n_owned; ++l) {
    const auto i = lm.input_id[l];
    neighbours.clear();
    for (auto k = nc.offsets[i]; k < nc.offsets[i + 1]; ++k)
      for (auto n : mesh.hexes[nc.cells[k]]) neighbours.push_back(n);
    std::sort(neighbours.begin(), neighbours.end());
    neighbours.erase(std::unique(neighbours.begin(), neighbours.end()), neighbours.end());
    for (auto n : neighbours) (owner[n] == lm.rank ? lm.diagonal_blocks[l] : lm.off_diagonal_blocks[l])++;
  }
  return lm;
}

}  // namespace pulmo::fsi::mesh
