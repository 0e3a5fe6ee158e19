// Every parameter of pulmo-fsi, declared once (pipeline/params.hpp): each module declares
// its own subsection; this gathers them for the stage, --help and --print-parameters.
#pragma once
#include "pipeline/params.hpp"
#include "solver/fsi/kernels/vms_element.hpp"

namespace pulmo::fsi {

void declare_fsi_parameters(Parameters& prm);
kernels::FluidCoefficients fluid_coefficients(const Parameters& prm);

}  // namespace pulmo::fsi
