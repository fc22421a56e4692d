// `eddy sample velocity --out` as files other tools read: a VTK ImageData
// (.vti) of a grid, or NumPy arrays (.npy: the velocity; .npz: velocity,
// jacobian, divergence and the sample coordinates) laid out as the Python
// client's Client.sample_velocity returns them.
//
// Layouts. eddyd returns grid samples with axis 0 fastest, as VTK orders
// points, so the .vti arrays are the response's values in order: velocity
// (3 components; vz = 0 in 2D), jacobian (9, row-major J[i][j] = dv_i/dx_j
// as in fields.proto; the z row and column 0 in 2D), divergence (1). The
// NumPy arrays are float64 in C order indexed [i0, i1(, i2)] (axis 0
// slowest): velocity grid + (d,), jacobian grid + (d, d), divergence grid;
// for --points, indexed by point.

#ifndef EDDY_CLIENT_CLI_FIELD_FILES_H_
#define EDDY_CLIENT_CLI_FIELD_FILES_H_

#include <string>
#include <vector>

#include "absl/status/status.h"
#include "client/cli/samples.h"
#include "eddy/v1/fields.pb.h"

namespace eddy::cli {

// .vti, .npy and .npz: the formats of this file, as written by
// WriteFieldFile (sample velocity takes them beside kSampleFormats).
extern const std::vector<SampleFormat> kFieldFileFormats;

// Writes `response` to `path` if its extension is one of kFieldFileFormats;
// OK and nothing written otherwise.
absl::Status WriteFieldFile(const std::string& path, const Where& where, double time,
                            const v1::SampleVelocityResponse& response);

// The .vti of a grid's samples. INVALID_ARGUMENT for --points.
absl::Status WriteVelocityVti(const std::string& path, const Where& where, double time,
                              const v1::SampleVelocityResponse& response);
// The velocity array as a .npy file.
absl::Status WriteVelocityNpy(const std::string& path, const Where& where,
                              const v1::SampleVelocityResponse& response);
// velocity, jacobian and divergence (when sampled) and the coordinates (x,
// y[, z] per grid axis, or points (n, d)) as a .npz archive.
absl::Status WriteVelocityNpz(const std::string& path, const Where& where,
                              const v1::SampleVelocityResponse& response);

}  // namespace eddy::cli

#endif  // EDDY_CLIENT_CLI_FIELD_FILES_H_
