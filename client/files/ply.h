// PLY (Turk 1994, paulbourke.net/dataformats/ply): one "vertex" element
// of float properties x y z, then vx vy vz and speed when given, as
// binary_little_endian 1.0 — what VTK's vtkPLYReader, MeshLab, Blender and
// ParaView read as a point cloud.

#ifndef EDDY_CLIENT_FILES_PLY_H_
#define EDDY_CLIENT_FILES_PLY_H_

#include <string>
#include <vector>

namespace eddy::files {

// A PLY file of positions.size() / 3 vertices. `velocities` (triples) and
// `speed` are empty or per vertex; `comment` (one line, may be empty) goes
// into the header.
// REQUIRES: positions.size() % 3 == 0; the optional arrays match it.
std::string PlyPointCloud(const std::vector<float>& positions, const std::vector<float>& velocities,
                          const std::vector<float>& speed, const std::string& comment);

}  // namespace eddy::files

#endif  // EDDY_CLIENT_FILES_PLY_H_
