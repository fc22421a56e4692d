// Flags that describe a velocity field (FieldSpec) or its parts (FbmSpec,
// CurlNoiseSpec, obstacles), shared by `session create|update`, `sample`,
// `lic` and `converge`. A flag that is not given leaves its proto field
// unset, so the server's documented default applies.

#ifndef EDDY_CLIENT_CLI_FIELD_FLAGS_H_
#define EDDY_CLIENT_CLI_FIELD_FLAGS_H_

#include <cstdint>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "client/cli/flags.h"
#include "eddy/v1/types.pb.h"

namespace eddy::cli {

// fBm bands: --octaves --frequency --lacunarity --gain --spectrum
// --amplitude --band-weights --region --region-gain.
struct FbmFlags {
  int32_t octaves = 4;
  double frequency = 1;
  double lacunarity = 2;
  double gain = 0.5;
  std::string spectrum = "gain";
  double amplitude = 1;
  std::string band_weights;
  std::string region;
  double region_gain = 2;
  std::string fade = "quintic";
};
void AddFbmFlags(FlagSet& flags, FbmFlags* values);
absl::Status BuildFbm(const FlagSet& flags, const FbmFlags& values, v1::FbmSpec* fbm);
bool AnyFbmFlagSet(const FlagSet& flags);

// The noise terms' values (curl noise, the noise vector field): --seed
// --time-scale, obstacles (--sphere --box --plane --influence; short specs
// read x,y,r in 2D) and the fBm flags. Part of the field flags below.
struct CurlFlags {
  uint64_t seed = 0;
  double time_scale = 0;
  std::vector<std::string> spheres, boxes, planes;
  double influence = 0.5;
  FbmFlags fbm;
};

// A whole field: --field KIND[,KIND...] (curl, noise = the noise vector
// field, uniform, rotation, vortex, plume = curl + an upward uniform wind),
// --dimension, the curl flags (which the noise vector field shares), and
// the analytic terms' --wind --center --axis --angular-rate --circulation
// --core-radius.
struct FieldFlags {
  std::string kinds = "curl";
  int32_t dimension = 3;
  CurlFlags curl;
  std::string wind;
  std::string center = "0,0,0";
  std::string axis = "0,0,1";
  double angular_rate = 1;
  double circulation = 1;
  double core_radius = 0.05;
};
void AddFieldFlags(FlagSet& flags, FieldFlags* values);
// True if any flag of AddFieldFlags was given.
bool AnyFieldFlagSet(const FlagSet& flags);
// Fills *field from the flags; with no field flag at all, leaves it empty
// (the server's default field).
absl::Status BuildField(const FlagSet& flags, const FieldFlags& values, v1::FieldSpec* field);

// "(x, y, z)", each %g.
std::string Vec3Text(const v1::Vec3& v);

// A one-line description of a field for people ("3D curl noise (seed 0,
// 4 octaves, f0 0.5) + uniform (0, 0.5, 0)").
std::string DescribeField(const v1::FieldSpec& field);

}  // namespace eddy::cli

#endif  // EDDY_CLIENT_CLI_FIELD_FLAGS_H_
