#include "client/cli/field_files.h"

#include <vector>

#include "absl/strings/str_cat.h"
#include "client/cli/parse.h"
#include "client/files/atomic_file.h"
#include "client/files/npz.h"
#include "client/files/vtk_xml.h"

namespace eddy::cli {
namespace {

std::string DoubleBytes(const std::vector<double>& v) {
  return std::string(reinterpret_cast<const char*>(v.data()), v.size() * sizeof(double));
}

// The sample counts per axis (grid) or {n} (points).
std::vector<uint64_t> SampleShape(const Where& where, const v1::SampleVelocityResponse& r) {
  if (!where.is_grid) return {r.count()};
  return std::vector<uint64_t>(r.grid_counts().begin(), r.grid_counts().end());
}

// `values` (`width` per sample, samples with axis 0 fastest) reordered to
// C order with axis 0 slowest, as a float64 array of shape + (tail).
files::NpyArray SampleArray(const std::string& name, const std::vector<uint64_t>& shape,
                            const google::protobuf::RepeatedField<double>& values,
                            const std::vector<uint64_t>& tail) {
  uint64_t width = 1;
  for (uint64_t t : tail) width *= t;
  const size_t k = shape.size();
  uint64_t count = 1;
  for (uint64_t n : shape) count *= n;
  std::vector<double> out(count * width);
  // Sample s (axis 0 fastest) has index (i0, i1, ...); its C-order place
  // is ((i0 * n1 + i1) * n2 + i2) ...
  std::vector<uint64_t> index(k, 0);
  for (uint64_t s = 0; s < count; ++s) {
    uint64_t place = 0;
    for (size_t a = 0; a < k; ++a) place = place * shape[a] + index[a];
    for (uint64_t c = 0; c < width; ++c) out[place * width + c] = values[s * width + c];
    for (size_t a = 0; a < k && ++index[a] == shape[a]; ++a) index[a] = 0;
  }
  std::vector<uint64_t> full = shape;
  full.insert(full.end(), tail.begin(), tail.end());
  return {name, files::NpyDtype::kFloat64, full, DoubleBytes(out)};
}

// Pads d-component vectors (or d x d matrices) to 3 (or 3 x 3).
std::vector<double> PadTo3(const google::protobuf::RepeatedField<double>& values, int d,
                           bool matrix) {
  const int in_width = matrix ? d * d : d, out_width = matrix ? 9 : 3;
  const size_t count = values.size() / in_width;
  std::vector<double> out(count * out_width, 0.0);
  for (size_t s = 0; s < count; ++s) {
    for (int i = 0; i < (matrix ? d : 1); ++i) {
      for (int j = 0; j < d; ++j) {
        const int from = matrix ? i * d + j : j, to = matrix ? i * 3 + j : j;
        out[s * out_width + to] = values[s * in_width + from];
      }
    }
  }
  return out;
}

}  // namespace

absl::Status WriteVelocityVti(const std::string& path, const Where& where, double time,
                              const v1::SampleVelocityResponse& r) {
  if (!where.is_grid) {
    return absl::InvalidArgumentError("--out: a .vti needs --grid, not --points");
  }
  const int d = static_cast<int>(r.dimension());
  files::VtkImageGeometry g;
  for (int k = 0; k < d && k < 3; ++k) {
    const uint32_t n = where.grid.counts(k);
    g.counts[k] = n;
    g.origin[k] = where.grid.min(k);
    g.spacing[k] = n > 1 ? (where.grid.max(k) - where.grid.min(k)) / (n - 1) : 1.0;
  }
  std::vector<files::VtkDataArray> arrays = {
      files::VtkFloat64Array("velocity", 3, PadTo3(r.velocities(), d, false))};
  if (!r.jacobians().empty()) {
    arrays.push_back(files::VtkFloat64Array("jacobian", 9, PadTo3(r.jacobians(), d, true)));
  }
  if (!r.divergence().empty()) {
    arrays.push_back(files::VtkFloat64Array(
        "divergence", 1, std::vector<double>(r.divergence().begin(), r.divergence().end())));
  }
  return files::WriteFileAtomically(path, files::VtkImageDataFile(g, arrays, {{"time", time}}));
}

absl::Status WriteVelocityNpy(const std::string& path, const Where& where,
                              const v1::SampleVelocityResponse& r) {
  return files::WriteNpy(
      path, SampleArray("velocity", SampleShape(where, r), r.velocities(), {r.dimension()}));
}

absl::Status WriteVelocityNpz(const std::string& path, const Where& where,
                              const v1::SampleVelocityResponse& r) {
  const std::vector<uint64_t> shape = SampleShape(where, r);
  const uint64_t d = r.dimension();
  std::vector<files::NpyArray> arrays = {SampleArray("velocity", shape, r.velocities(), {d})};
  if (!r.jacobians().empty())
    arrays.push_back(SampleArray("jacobian", shape, r.jacobians(), {d, d}));
  if (!r.divergence().empty()) {
    arrays.push_back(SampleArray("divergence", shape, r.divergence(), {}));
  }
  if (where.is_grid) {
    // The sample positions along each axis, as numpy.linspace(min, max, n).
    for (int k = 0; k < where.grid.counts_size(); ++k) {
      const uint32_t n = where.grid.counts(k);
      std::vector<double> axis(n);
      for (uint32_t i = 0; i < n; ++i) {
        axis[i] = n > 1 ? where.grid.min(k) + (where.grid.max(k) - where.grid.min(k)) * i / (n - 1)
                        : where.grid.min(k);
      }
      arrays.push_back({kAxisNames[k], files::NpyDtype::kFloat64, {n}, DoubleBytes(axis)});
    }
  } else {
    const std::vector<double> coords(where.points.coords().begin(), where.points.coords().end());
    arrays.push_back({"points", files::NpyDtype::kFloat64, {r.count(), d}, DoubleBytes(coords)});
  }
  return files::WriteNpz(path, arrays);
}

}  // namespace eddy::cli

namespace eddy::cli {

const std::vector<SampleFormat> kFieldFileFormats = {
    {"vti",
     "VTK ImageData (ParaView): point data velocity (3), jacobian (9, J[i][j] = dv_i/dx_j), "
     "divergence",
     true},
    {"npy", "NumPy float64 array of the velocity, shape grid + (d,) as Client.sample_velocity",
     false},
    {"npz", "NumPy archive: velocity, jacobian, divergence (when sampled) and x, y[, z] or points",
     false},
};

absl::Status WriteFieldFile(const std::string& path, const Where& where, double time,
                            const v1::SampleVelocityResponse& response) {
  const std::string ext = Extension(path);
  if (ext == "vti") return WriteVelocityVti(path, where, time, response);
  if (ext == "npy") return WriteVelocityNpy(path, where, response);
  if (ext == "npz") return WriteVelocityNpz(path, where, response);
  return absl::OkStatus();
}

}  // namespace eddy::cli
