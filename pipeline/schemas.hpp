// The files stages hand each other, named once. pipeline/README.md describes each
// schema in full; the checks here run whenever a stage reads one of them.
#pragma once
#include <string>
#include <vector>

class vtkPolyData;

namespace pulmo {
class Table;

namespace schema {

// bc.csv: column "t" [s], strictly increasing, then one column per named pressure
// signal [Pa] (p_in, p_out, ...). Written by pulmo-circulation, read by pulmo-fsi.
constexpr const char* bc_time = "t";
void check_bc_table(const Table& bc);  // InputError naming the file and the row

// monitor.csv: one row per time step, written by pulmo-fsi.
const std::vector<std::string>& monitor_required_columns();  // t, c, dc_dt, krylov_its, step_s
void check_monitor_table(const Table& monitor);

// Valve surface arrays (point data unless said otherwise).
constexpr const char* leaflet_id = "LeafletId";                // int, 0, 1, 2
constexpr const char* attachment = "Attachment";               // 1 on the attachment line
constexpr const char* free_edge = "FreeEdge";                  // 1 on the free edge
constexpr const char* open_displacement = "OpenDisplacement";  // 3 comps [m], closed + g = open
constexpr const char* normals = "Normals";                     // 3 comps, unit, downstream
constexpr const char* resize_weight = "ResizeWeight";          // 0..1 (valve placement)
// Template stent (field data).
constexpr const char* stent_vertices = "StentVertices";        // 6 x 3 [m or template unit]
constexpr const char* stent_ring = "StentRing";                // n x 3

// Checks a valve surface read from `file` has the arrays a solver needs.
void check_valve_surface(vtkPolyData* valve, const std::string& file, bool need_open_displacement);

}  // namespace schema
}  // namespace pulmo
