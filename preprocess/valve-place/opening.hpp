// pulmo-valve-open's algorithm (thesis 3.2.3): the template's closed-to-open displacement
// carried through the placement's rotation and scale, adapted so the open leaflets lie
// along the wall without crossing it, and smoothed on the surface (Jacobi, attachment
// pinned at zero displacement).
#pragma once
#include <vtkSmartPointer.h>

#include <nlohmann/json.hpp>

#include "preprocess/valve-place/registration.hpp"
#include "preprocess/valve-place/surface_tools.hpp"

class vtkPolyData;

namespace pulmo {
class Parameters;
}

namespace pulmo::valve {

struct OpenOptions {
  double wall_gap = 3e-4;      // m: the open leaflets are brought to this distance from the wall
  double pull = 1.0;           // fraction of the stand-off removed per adaptation (0: no pull)
  int adapt_iterations = 10;   // adapt-then-smooth rounds
  int smoothing_iterations = 5;  // Jacobi sweeps per round
  double smoothing_relaxation = 0.5;
  double interior_margin = 1e-4;  // m: no open point closer to the wall than this outside it
  int unfold_rounds = 20;         // local repair rounds for folded open triangles; 0: a fold is an error
};
void declare_open_parameters(Parameters& p);
OpenOptions open_options_from(const Parameters& p);

// The closed valve's placement transform (field data TemplateToPatient), InputError if absent.
Similarity read_placement_transform(vtkPolyData* closed, const std::string& file);

struct Opening {
  Points displacement;  // g per point, metres (closed + g = open)
  int pulled = 0, pushed = 0;
  double max_open_signed_distance = 0;  // m (negative: every point inside)
  double mean_wall_gap = 0;             // m, over the non-attachment points of the open valve
  int folded_before_repair = 0;         // open triangles turned over before the repair
  int unfolded_points = 0;              // points of the open valve the repair moved
  int folded_open = 0;                  // left in the open valve: always 0 (else NumericalError)
  int folded_midway = 0;                // most folded triangles of closed + c g, c = 1/4, 1/2, 3/4
  nlohmann::json report() const;
};

// `carried` is the template's OpenDisplacement mapped by the placement (linear part).
// InputError naming `file` when the closed valve itself has folded triangles; a fold of the
// open valve is repaired locally (unfold_triangles) or is a NumericalError naming it.
Opening open_valve(vtkPolyData* closed, const Points& carried, const Lumen& lumen, const OpenOptions& o,
                   const std::string& file = "closed valve");

}  // namespace pulmo::valve
