// The parameters of pulmo-synth, each declared once. The artery's dimensions default to
// the chosen --preset: a key set in a --prm file or with --set overrides the preset, and
// the resolved values are written back so that <output>.used.prm reproduces the run.
#pragma once
#include <string>

#include "pipeline/params.hpp"
#include "preprocess/synth/artery.hpp"
#include "preprocess/synth/valve_template.hpp"

namespace pulmo::synth {

void declare_artery_parameters(Parameters& p);
struct ArteryRequest {
  ArteryShape shape;
  ArteryMeshing meshing;
  LandmarkOptions landmarks;
};
// Resolves preset + overrides (and records them in `p`); InputError for a bad preset.
ArteryRequest read_artery_parameters(Parameters& p, const std::string& preset);

void declare_valve_parameters(Parameters& p);
ValveTemplateShape read_valve_parameters(const Parameters& p);

}  // namespace pulmo::synth
