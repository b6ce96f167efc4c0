#pragma once
// Volume files.
//
// OpenDX scalar fields in the dialect APBS writes (gridpositions / gridconnections / array,
// values with z fastest), which APBS tools, VMD, PyMOL and ParaView read; and VTK XML image data
// (.vti, base64-encoded binary, x fastest) for ParaView. Writers are atomic (see atomic_file.hpp).

#include <string>
#include <vector>

#include "mesher/volume/regular_grid.hpp"

namespace molmesh {

void write_dx(const std::string& path, const ScalarGrid& grid, const std::string& comment = "");

// Reads an OpenDX scalar field as APBS writes it. Throws InputError naming the file and line for
// anything malformed: missing headers, non-positive counts, sheared deltas, non-numeric, NaN or
// infinite values, or too few/too many values.
ScalarGrid read_dx(const std::string& path);

// Writes one or more fields on the same grid as named point-data arrays.
void write_vti(const std::string& path, const std::vector<std::string>& names,
               const std::vector<const ScalarGrid*>& fields);

}  // namespace molmesh
