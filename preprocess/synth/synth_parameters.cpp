#include "preprocess/synth/synth_parameters.hpp"

#include <fmt/format.h>

namespace pulmo::synth {

namespace {

struct ShapeKey {
  const char* path;
  const char* unit;
  const char* doc;
  double ArteryShape::*member;
  double min;
};

const ShapeKey shape_keys[] = {
    {"artery/rvot_diameter", "mm", "diameter of the right-ventricular outflow tract at the inlet", &ArteryShape::rvot_diameter, 0},
    {"artery/rvot_length", "mm", "inlet to valve annulus, along the axis", &ArteryShape::rvot_length, 0},
    {"artery/annulus_diameter", "mm", "diameter of the valve annulus (the narrowest section of the root)", &ArteryShape::annulus_diameter, 0},
    {"artery/sinus_height", "mm", "annulus to sino-tubular junction: the sinus bulges lie in between", &ArteryShape::sinus_height, 0},
    {"artery/sinus_bulge", "mm", "radial depth of each of the three sinus bulges", &ArteryShape::sinus_bulge, 0},
    {"artery/commissure_height", "mm", "annulus to the top of the commissures (where the commissure landmarks lie)", &ArteryShape::commissure_height, 0},
    {"artery/ring_offset", "mm", "sino-tubular junction to the ring (stent) plane", &ArteryShape::ring_offset, 0},
    {"artery/trunk_diameter", "mm", "diameter of the pulmonary trunk", &ArteryShape::trunk_diameter, 0},
    {"artery/trunk_length", "mm", "annulus to bifurcation, along the centreline", &ArteryShape::trunk_length, 0},
    {"artery/trunk_bend", "degree", "total turn of the trunk centreline past the ring plane", &ArteryShape::trunk_bend_deg, -90},
    {"artery/rpa_diameter", "mm", "diameter of the right pulmonary artery", &ArteryShape::rpa_diameter, 0},
    {"artery/lpa_diameter", "mm", "diameter of the left pulmonary artery", &ArteryShape::lpa_diameter, 0},
    {"artery/rpa_length", "mm", "bifurcation to the RPA outlet, along its centreline", &ArteryShape::rpa_length, 0},
    {"artery/lpa_length", "mm", "bifurcation to the LPA outlet, along its centreline", &ArteryShape::lpa_length, 0},
    {"artery/bifurcation_angle", "degree", "angle between the RPA and LPA directions", &ArteryShape::bifurcation_angle_deg, 0},
    {"artery/rpa_angle_share", "", "fraction of the bifurcation angle on the RPA side of the trunk direction", &ArteryShape::rpa_angle_share, 0},
    {"artery/branch_plane", "degree", "azimuth of the bifurcation plane about the trunk tangent, from the bend plane", &ArteryShape::branch_plane_deg, -180},
    {"artery/blend_radius", "mm", "radius of the smooth union at the bifurcation (the carina uses 0.75 of it)", &ArteryShape::blend_radius, 0},
    {"artery/commissure_angle", "degree", "azimuth of commissure 0 about the valve axis", &ArteryShape::commissure_angle_deg, -360},
};

constexpr long tree_target_triangles = 40000;  // preset tree: about 2 MB of binary STL

std::string list_text(const double* v, int n) {
  std::string out;
  for (int i = 0; i < n; ++i) out += (i ? ", " : "") + fmt::format("{}", v[i]);
  return out;
}

}  // namespace

void declare_artery_parameters(Parameters& p) {
  const ArteryShape a;  // patient-a: the declared defaults
  for (const auto& k : shape_keys)
    p.real(k.path, a.*(k.member), k.unit, std::string(k.doc) + " (default: from --preset)", k.min);
  p.real_list("artery/rotation", list_text(a.rotation_deg.data(), 3), "degree",
              "rotation of the valve frame into the patient frame: about Z, then Y, then X (default: from --preset)");
  p.real_list("artery/origin", list_text(a.origin.data(), 3), "mm",
              "RVOT inlet centre in the patient frame (default: from --preset)");
  // The tree: generations > 1 splits the RPA and LPA further.
  p.integer("artery/generations", a.generations,
            "vessel generations below the trunk: 1 = RPA and LPA are the outlets; G > 1 = uneven Murray "
            "bifurcations down to generation G, 2^G outlets (default: from --preset; 1 for the patients, "
            + std::to_string(preset_shape("tree").generations) + " for tree)", 1, 10);
  p.real("artery/split_ratio", a.split_ratio, "",
         "r_minor / r_major at every bifurcation below the RPA and LPA (r_parent^3 = r_major^3 + r_minor^3); "
         "0 = the ratio that makes the narrowest outlet artery/outlet_diameter (within 0.3..0.85)", 0, 1);
  p.real("artery/outlet_diameter", a.outlet_diameter, "mm",
         "diameter of the tree's narrowest outlet when artery/split_ratio = 0 (at least 1 mm)", 0);
  p.real("artery/branch_length_ratio", a.branch_length_ratio, "",
         "a tree daughter's centreline length: ratio * its radius + 1.5 parent radii (the part inside the junction)",
         2, 20);
  const ArteryMeshing m;
  p.real("mesh/grid_spacing", m.grid_spacing, "mm",
         "voxel size of the contoured implicit lumen (tree: the widest vessels' zone; narrower vessels get "
         "min(grid_spacing, r / 4) automatically)", 0.05, 5);
  p.integer("mesh/target_triangles", m.target_triangles,
            "triangles after decimation (approximate; default " + std::to_string(m.target_triangles) + ", " +
                std::to_string(tree_target_triangles) + " with --preset tree)",
            1000, 500000);
  p.real("mesh/surface_noise", m.surface_noise, "mm",
         "standard deviation of the random normal displacement (segmentation roughness)", 0);
  p.integer("mesh/seed", m.seed, "random seed of the surface noise", 0);
  const LandmarkOptions lm;
  p.real("landmarks/noise", lm.noise, "mm", "RMS length of the random error of each hand-picked landmark (0: exact)", 0);
  p.integer("landmarks/seed", lm.seed, "random seed of the landmark noise", 0);
}

ArteryRequest read_artery_parameters(Parameters& p, const std::string& preset) {
  ArteryRequest r;
  const ArteryShape base = preset_shape(preset);
  const std::string from = "preset " + preset;
  for (const auto& k : shape_keys) {
    if (!p.was_set(k.path)) p.set(k.path, fmt::format("{}", base.*(k.member)), from);
    r.shape.*(k.member) = p.get_real(k.path);
  }
  if (!p.was_set("artery/rotation")) p.set("artery/rotation", list_text(base.rotation_deg.data(), 3), from);
  if (!p.was_set("artery/origin")) p.set("artery/origin", list_text(base.origin.data(), 3), from);
  const auto rot = p.get_point("artery/rotation"), origin = p.get_point("artery/origin");
  r.shape.rotation_deg = rot;
  r.shape.origin = Vec3(origin[0], origin[1], origin[2]);
  if (!p.was_set("artery/generations")) p.set("artery/generations", std::to_string(base.generations), from);
  r.shape.generations = p.get_int("artery/generations");
  for (const auto& [key, member] : {std::pair<const char*, double ArteryShape::*>{"artery/split_ratio", &ArteryShape::split_ratio},
                                    {"artery/outlet_diameter", &ArteryShape::outlet_diameter},
                                    {"artery/branch_length_ratio", &ArteryShape::branch_length_ratio}}) {
    if (!p.was_set(key)) p.set(key, fmt::format("{}", base.*member), from);
    r.shape.*member = p.get_real(key);
  }
  if (preset == "tree" && !p.was_set("mesh/target_triangles"))
    p.set("mesh/target_triangles", std::to_string(tree_target_triangles), from);
  r.meshing.grid_spacing = p.get_real("mesh/grid_spacing");
  r.meshing.target_triangles = p.get_int("mesh/target_triangles");
  r.meshing.surface_noise = p.get_real("mesh/surface_noise");
  r.meshing.seed = p.get_int("mesh/seed");
  r.landmarks.noise = p.get_real("landmarks/noise");
  r.landmarks.seed = p.get_int("landmarks/seed");
  return r;
}

void declare_valve_parameters(Parameters& p) {
  const ValveTemplateShape v;
  p.real("valve/annulus_radius", v.annulus_radius, "mm", "radius R of the cylinder the leaflets attach to", 0);
  p.real("valve/commissure_height", v.commissure_height, "mm", "height H_c of the commissures above the leaflet nadirs", 0);
  p.real("valve/stent_height", v.stent_height, "mm", "height H_s of the stent (ring) plane above the nadirs", 0);
  p.real("valve/stent_radius", v.stent_radius, "mm", "radius of the circle through the six stent vertices", 0);
  p.real("valve/coaptation_gap", v.coaptation_gap, "mm", "distance between neighbouring closed free edges", 0);
  p.real("valve/free_edge_sag", v.free_edge_sag, "", "the closed free edges meet at height H_c (1 - sag)", 0, 0.5);
  p.real("valve/belly_depth", v.belly_depth, "", "upstream bulge of the closed leaflets, times H_c", 0, 0.35);
  p.real("valve/open_radius", v.open_radius, "mm", "radius of the middle of each open free edge", 0);
  p.real("valve/commissure_angle", v.commissure_angle_deg, "degree", "azimuth of commissure 0 from +x", -360, 360);
  p.integer("mesh/circumferential_cells", v.circumferential_cells, "cells per leaflet from commissure to commissure", 8, 1000);
  p.integer("mesh/radial_cells", v.radial_cells, "cells per leaflet from attachment to free edge", 4, 500);
  p.integer("mesh/stent_ring_points", v.stent_ring_points, "points of the StentRing circle", 12, 10000);
}

ValveTemplateShape read_valve_parameters(const Parameters& p) {
  ValveTemplateShape v;
  v.annulus_radius = p.get_real("valve/annulus_radius");
  v.commissure_height = p.get_real("valve/commissure_height");
  v.stent_height = p.get_real("valve/stent_height");
  v.stent_radius = p.get_real("valve/stent_radius");
  v.coaptation_gap = p.get_real("valve/coaptation_gap");
  v.free_edge_sag = p.get_real("valve/free_edge_sag");
  v.belly_depth = p.get_real("valve/belly_depth");
  v.open_radius = p.get_real("valve/open_radius");
  v.commissure_angle_deg = p.get_real("valve/commissure_angle");
  v.circumferential_cells = p.get_int("mesh/circumferential_cells");
  v.radial_cells = p.get_int("mesh/radial_cells");
  v.stent_ring_points = p.get_int("mesh/stent_ring_points");
  return v;
}

}  // namespace pulmo::synth
