// VTK XML files (the "VTK File Formats" chapter of the VTK User's Guide,
// kitware.com/vtk-file-formats), as ParaView and VTK's readers take them:
//
//   .vtp  PolyData: points with one vertex cell each (so they are drawn),
//         point data arrays and field data scalars;
//   .vti  ImageData: a regular grid (origin, spacing, whole extent) with
//         point data arrays;
//   .pvd  a Collection naming one file per time step.
//
// The .vtp and .vti arrays are binary appended data: <AppendedData
// encoding="raw">, an underscore, then each array as a UInt64 byte count
// (header_type="UInt64") and its little-endian elements; each DataArray
// names its offset from the underscore. Field data scalars are ASCII.
//
// Example:
//   std::string vtp = VtkPolyDataFile(VtkFloat32Array("Points", 3, xyz),
//                                     {VtkFloat32Array("speed", 1, speed)},
//                                     {{"step", int64_t{42}}});

#ifndef EDDY_CLIENT_FILES_VTK_XML_H_
#define EDDY_CLIENT_FILES_VTK_XML_H_

#include <cstdint>
#include <string>
#include <variant>
#include <vector>

namespace eddy::files {

enum class VtkType { kFloat32, kFloat64, kInt32, kInt64, kUInt64 };

// "Float32", "Float64", "Int32", "Int64", "UInt64".
const char* VtkTypeName(VtkType type);

// One array of tuples of `components` elements; `bytes` holds them in
// memory (little-endian) order, tuple after tuple.
struct VtkDataArray {
  std::string name;
  VtkType type = VtkType::kFloat32;
  int components = 1;
  std::string bytes;
};
VtkDataArray VtkFloat32Array(std::string name, int components, const std::vector<float>& values);
VtkDataArray VtkFloat64Array(std::string name, int components, const std::vector<double>& values);

// One field data value (a one-tuple array): Int64, UInt64 or Float64.
struct VtkFieldValue {
  std::string name;
  std::variant<int64_t, uint64_t, double> value;
};

// A .vtp file of `points` (Float32 or Float64, 3 components), one vertex
// cell per point (connectivity and offsets Int64), `point_data` (each with
// as many tuples as points; a 3-component array named first among them is
// the active Vectors, a 1-component one the active Scalars) and
// `field_data`.
std::string VtkPolyDataFile(const VtkDataArray& points, const std::vector<VtkDataArray>& point_data,
                            const std::vector<VtkFieldValue>& field_data);

// A regular grid: counts[k] samples along axis k from origin[k], spacing[k]
// apart (axis 0 fastest in the point data, as VTK orders it).
struct VtkImageGeometry {
  uint64_t counts[3] = {1, 1, 1};
  double origin[3] = {0, 0, 0};
  double spacing[3] = {1, 1, 1};
};

// A .vti file of `geometry` and `point_data` (each with counts[0] *
// counts[1] * counts[2] tuples; 3 components: Vectors, 9: Tensors, 1:
// Scalars, the first of each).
std::string VtkImageDataFile(const VtkImageGeometry& geometry,
                             const std::vector<VtkDataArray>& point_data,
                             const std::vector<VtkFieldValue>& field_data);

// One time step of a collection: `file` relative to the .pvd's directory.
struct PvdDataSet {
  double time = 0;
  std::string file;
};
// A .pvd collection of `datasets` in order.
std::string PvdCollection(const std::vector<PvdDataSet>& datasets);

}  // namespace eddy::files

#endif  // EDDY_CLIENT_FILES_VTK_XML_H_
