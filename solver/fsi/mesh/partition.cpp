#include "solver/fsi/mesh/partition.hpp"

#include <cstdint>
#include <cstdio>  // before scotch.h, which uses FILE without including it

#include <scotch.h>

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

namespace {

// Scotch's graph partition of the CSR graph into `parts`, deterministic (Scotch 7 context
// options: the same partition on every run).
std::vector<int> scotch_partition(const std::vector<GlobalIndex>& offsets, const std::vector<GlobalIndex>& adjacency,
                                  int parts, const std::string& source) {
  const auto n = static_cast<SCOTCH_Num>(offsets.size() - 1);
  std::vector<SCOTCH_Num> vert(offsets.begin(), offsets.end()), edge(adjacency.begin(), adjacency.end());
  std::vector<SCOTCH_Num> part(static_cast<size_t>(n), 0);
  SCOTCH_Context context;
  SCOTCH_Graph graph, bound;
  SCOTCH_Strat strategy;
  SCOTCH_contextInit(&context);
  SCOTCH_contextOptionSetNum(&context, SCOTCH_OPTIONNUMDETERMINISTIC, 1);
  SCOTCH_contextOptionSetNum(&context, SCOTCH_OPTIONNUMRANDOMFIXEDSEED, 1);
  SCOTCH_graphInit(&graph);
  SCOTCH_graphInit(&bound);
  SCOTCH_stratInit(&strategy);
  int status = SCOTCH_graphBuild(&graph, 0, n, vert.data(), nullptr, nullptr, nullptr,
                                 static_cast<SCOTCH_Num>(edge.size()), edge.data(), nullptr);
  if (status == 0) status = SCOTCH_contextBindGraph(&context, &graph, &bound);
  if (status == 0) status = SCOTCH_graphPart(&bound, parts, &strategy, part.data());
  SCOTCH_stratExit(&strategy);
  SCOTCH_graphExit(&bound);
  SCOTCH_graphExit(&graph);
  SCOTCH_contextExit(&context);
  require_internal(status == 0, fmt::format("{}: Scotch could not partition the dual graph of the hexahedra "
                                            "({} cells into {} parts)", source, n, parts));
  return std::vector<int>(part.begin(), part.end());
}

}  // namespace

std::vector<int> partition_cells(MPI_Comm comm, const HexMesh& mesh) {
  int size = 1, rank = 0;
  MPI_Comm_size(comm, &size);
  MPI_Comm_rank(comm, &rank);
  const GlobalIndex n = mesh.n_cells();
  std::vector<int> part(n, 0);
  if (size == 1) return part;
  std::vector<GlobalIndex> offsets, adjacency;
  dual_graph(mesh, offsets, adjacency);
  // Rank 0 partitions the whole dual graph with Scotch in its deterministic mode (fixed
  // seed, no thread races) and broadcasts the result: through PETSc's PTScotch the
  // partition changed from run to run, and with it every parallel result at the solver's
  // tolerance (two identical 2-rank runs of patient-a differed from the first step).
  if (rank == 0) part = scotch_partition(offsets, adjacency, size, mesh.source);
  MPI_Bcast(part.data(), static_cast<int>(n), MPI_INT, 0, comm);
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
