#include "client/cli/snapshot_files.h"

#include <sys/stat.h>

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <vector>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_join.h"
#include "absl/strings/str_split.h"
#include "client/cli/parse.h"
#include "client/cli/recording.h"
#include "client/files/atomic_file.h"
#include "client/files/npz.h"
#include "client/files/ply.h"
#include "client/files/vtk_xml.h"

namespace eddy::cli {
namespace {

// "run.pvd" -> "run": `path` without its extension.
std::string Stem(const std::string& path) { return path.substr(0, path.rfind('.')); }

// The last part of a path.
std::string BaseName(const std::string& path) {
  const size_t slash = path.rfind('/');
  return slash == std::string::npos ? path : path.substr(slash + 1);
}

// OK if a file can be created at `path` (tried with its temporary name,
// removed again), so that a bad --out fails before the stream starts.
absl::Status CheckWritable(const std::string& path) {
  if (absl::Status s = files::CheckNotDirectory(path); !s.ok()) return s;
  const std::string probe = files::TemporaryPath(path);
  std::FILE* f = std::fopen(probe.c_str(), "wb");
  if (f == nullptr) {
    return absl::UnavailableError(absl::StrCat("cannot write ", path, ": ", std::strerror(errno)));
  }
  std::fclose(f);
  std::remove(probe.c_str());
  return absl::OkStatus();
}

// Particle index i of a snapshot in the session (i * stride), as Int64.
std::vector<int64_t> ParticleIndices(const v1::Snapshot& s) {
  std::vector<int64_t> ids(s.particle_count());
  for (size_t i = 0; i < ids.size(); ++i) ids[i] = static_cast<int64_t>(i * s.stride());
  return ids;
}

// --- .pvd + .vtp -------------------------------------------------------------

class PvdWriter : public SnapshotWriter {
 public:
  static absl::StatusOr<std::unique_ptr<SnapshotWriter>> Open(const std::string& path) {
    if (absl::Status s = CheckWritable(path); !s.ok()) return s;
    std::unique_ptr<PvdWriter> w(new PvdWriter(path));
    struct stat st;
    if (stat(w->directory_.c_str(), &st) == 0) {
      if (!S_ISDIR(st.st_mode)) {
        return absl::FailedPreconditionError(
            absl::StrCat("cannot write ", path, ": its snapshots go to ", w->directory_,
                         "/, which exists and is not a directory"));
      }
    } else if (mkdir(w->directory_.c_str(), 0777) != 0) {
      return absl::UnavailableError(
          absl::StrCat("cannot create ", w->directory_, "/: ", std::strerror(errno)));
    } else {
      w->created_directory_ = true;
    }
    return std::unique_ptr<SnapshotWriter>(std::move(w));
  }

  absl::Status Write(const v1::Snapshot& s) override {
    absl::StatusOr<DecodedSnapshot> d = DecodeSnapshot(s);
    if (!d.ok()) return d.status();
    std::vector<files::VtkDataArray> point_data;
    if (!d->velocities.empty())
      point_data.push_back(files::VtkFloat32Array("velocity", 3, d->velocities));
    if (!d->speed.empty()) point_data.push_back(files::VtkFloat32Array("speed", 1, d->speed));
    const std::vector<int64_t> ids = ParticleIndices(s);
    point_data.push_back({"particle", files::VtkType::kInt64, 1,
                          std::string(reinterpret_cast<const char*>(ids.data()), ids.size() * 8)});
    const std::string vtp =
        files::VtkPolyDataFile(files::VtkFloat32Array("Points", 3, d->positions), point_data,
                               {{"TimeValue", s.time()},
                                {"time", s.time()},
                                {"step", static_cast<int64_t>(s.step())},
                                {"sequence", static_cast<uint64_t>(s.sequence())},
                                {"stride", static_cast<uint64_t>(s.stride())},
                                {"total_particles", static_cast<uint64_t>(s.total_particles())}});
    const std::string name = absl::StrFormat("%s/%s_%06d.vtp", base_, base_, datasets_.size());
    if (absl::Status w = files::WriteFileAtomically(Sibling(name), vtp); !w.ok()) return w;
    datasets_.push_back({s.time(), name});
    return files::WriteFileAtomically(path_, files::PvdCollection(datasets_));
  }

  // An empty collection when no snapshot came (and the directory removed
  // again if this watch made it).
  absl::Status Close() override {
    if (!datasets_.empty()) return absl::OkStatus();
    if (created_directory_) rmdir(directory_.c_str());
    return files::WriteFileAtomically(path_, files::PvdCollection({}));
  }

  std::string WrittenTo() const override {
    return absl::StrCat(path_, " (", datasets_.size(), " .vtp files in ", directory_, "/)");
  }

 private:
  explicit PvdWriter(std::string path)
      : path_(std::move(path)), directory_(Stem(path_)), base_(BaseName(directory_)) {}

  // `name` (relative to the .pvd's directory) as a path.
  std::string Sibling(const std::string& name) const {
    const size_t slash = path_.rfind('/');
    return slash == std::string::npos ? name : path_.substr(0, slash + 1) + name;
  }

  std::string path_;       // "out/run.pvd"
  std::string directory_;  // "out/run": the .vtp files
  std::string base_;       // "run": their directory and name prefix, from the .pvd
  bool created_directory_ = false;
  std::vector<files::PvdDataSet> datasets_;
};

// --- .npz --------------------------------------------------------------------

class NpzSnapshotWriter : public SnapshotWriter {
 public:
  static absl::StatusOr<std::unique_ptr<SnapshotWriter>> Open(const std::string& path) {
    absl::StatusOr<std::unique_ptr<files::NpzWriter>> npz = files::NpzWriter::Create(path);
    if (!npz.ok()) return npz.status();
    return std::unique_ptr<SnapshotWriter>(new NpzSnapshotWriter(path, *std::move(npz)));
  }

  absl::Status Write(const v1::Snapshot& s) override {
    absl::StatusOr<DecodedSnapshot> d = DecodeSnapshot(s);
    if (!d.ok()) return d.status();
    const bool velocities = !d->velocities.empty(), speed = !d->speed.empty();
    if (frames_ == 0) {
      if (absl::Status st = Declare(s.particle_count(), velocities, speed); !st.ok()) return st;
    } else if (s.particle_count() != n_ || velocities != velocities_ || speed != speed_) {
      return absl::FailedPreconditionError(absl::StrFormat(
          "snapshot %d (sequence %d) has %d particles%s where the first had %d%s: a .npz holds "
          "the same particles in every frame; the %d frames before it are in %s; record to "
          ".pvd (one file per snapshot) for a changing count",
          frames_ + 1, s.sequence(), s.particle_count(), velocities ? " with velocities" : "", n_,
          velocities_ ? " with velocities" : "", frames_, path_));
    }
    const int64_t step = s.step();
    const double time = s.time();
    const uint64_t sequence = s.sequence();
    absl::Status st = npz_->AppendRow("positions", Bytes(d->positions));
    if (st.ok())
      st = npz_->AppendRow("steps", std::string(reinterpret_cast<const char*>(&step), 8));
    if (st.ok())
      st = npz_->AppendRow("times", std::string(reinterpret_cast<const char*>(&time), 8));
    if (st.ok()) {
      st = npz_->AppendRow("sequences", std::string(reinterpret_cast<const char*>(&sequence), 8));
    }
    if (st.ok() && velocities) st = npz_->AppendRow("velocities", Bytes(d->velocities));
    if (st.ok() && speed) st = npz_->AppendRow("speed", Bytes(d->speed));
    if (st.ok()) ++frames_;
    return st;
  }

  absl::Status Close() override {
    if (frames_ == 0) {
      if (absl::Status st = Declare(0, false, false); !st.ok()) return st;
    }
    return npz_->Close();
  }

  std::string WrittenTo() const override {
    return absl::StrCat(path_, " (", frames_, " frames of ", n_, " particles)");
  }

 private:
  NpzSnapshotWriter(std::string path, std::unique_ptr<files::NpzWriter> npz)
      : path_(std::move(path)), npz_(std::move(npz)) {}

  static std::string Bytes(const std::vector<float>& v) {
    return std::string(reinterpret_cast<const char*>(v.data()), v.size() * sizeof(float));
  }

  absl::Status Declare(uint32_t n, bool velocities, bool speed) {
    n_ = n;
    velocities_ = velocities;
    speed_ = speed;
    using files::NpyDtype;
    absl::Status st = npz_->DeclareArray("positions", NpyDtype::kFloat32, {n, 3});
    if (st.ok()) st = npz_->DeclareArray("steps", NpyDtype::kInt64, {});
    if (st.ok()) st = npz_->DeclareArray("times", NpyDtype::kFloat64, {});
    if (st.ok()) st = npz_->DeclareArray("sequences", NpyDtype::kUint64, {});
    if (st.ok() && velocities) st = npz_->DeclareArray("velocities", NpyDtype::kFloat32, {n, 3});
    if (st.ok() && speed) st = npz_->DeclareArray("speed", NpyDtype::kFloat32, {n});
    return st;
  }

  std::string path_;
  std::unique_ptr<files::NpzWriter> npz_;
  uint64_t frames_ = 0;
  uint32_t n_ = 0;  // particles per frame, from the first
  bool velocities_ = false, speed_ = false;
};

// --- .ply --------------------------------------------------------------------

class PlyWriter : public SnapshotWriter {
 public:
  static absl::StatusOr<std::unique_ptr<SnapshotWriter>> Open(const std::string& path) {
    if (absl::Status s = CheckWritable(path); !s.ok()) return s;
    return std::unique_ptr<SnapshotWriter>(new PlyWriter(path));
  }

  absl::Status Write(const v1::Snapshot& s) override {
    if (written_) return absl::FailedPreconditionError(absl::StrCat(path_, " holds one snapshot"));
    absl::StatusOr<DecodedSnapshot> d = DecodeSnapshot(s);
    if (!d.ok()) return d.status();
    const std::string comment = absl::StrFormat("eddy session %s sequence %d step %d time %.17g",
                                                s.session_id(), s.sequence(), s.step(), s.time());
    written_ = true;
    return files::WriteFileAtomically(
        path_, files::PlyPointCloud(d->positions, d->velocities, d->speed, comment));
  }

  absl::Status Close() override { return absl::OkStatus(); }

  std::string WrittenTo() const override { return written_ ? path_ : path_ + " (not written)"; }

 private:
  explicit PlyWriter(std::string path) : path_(std::move(path)) {}

  std::string path_;
  bool written_ = false;
};

absl::StatusOr<std::unique_ptr<SnapshotWriter>> OpenRecording(const std::string& path) {
  absl::StatusOr<std::unique_ptr<RecordingWriter>> w = RecordingWriter::Open(path);
  if (!w.ok()) return w.status();
  return std::unique_ptr<SnapshotWriter>(*std::move(w));
}

// Every --out format of `eddy watch`; RecordingFormatFor also takes .jsonl
// for .ndjson.
const SnapshotFormat kSnapshotFormats[] = {
    {"ndjson", "one Snapshot per line as protobuf JSON", 0, OpenRecording},
    {"csv", "sequence,step,time,particle,x,y,z[,vx,vy,vz][,speed], one row per particle", 0,
     OpenRecording},
    {"bin",
     "little-endian: 16-byte header \"EDDYREC1\", u32 version 1, u32 0; then per\n"
     "snapshot u32 record_bytes, u64 sequence, i64 step, f64 time, u64 skipped,\n"
     "u64 total_particles, u64 stride, u32 dimension, u32 particle_count,\n"
     "u32 encoding (1 float32, 2 quantized16), u32 flags (1 velocities, 2 speed),\n"
     "f64 bounds[6] (min xyz, max xyz), f64 velocity_scale, f64 max_speed\n"
     "(128 bytes), then positions (count*3 elements), velocities, speed, as in\n"
     "the Snapshot message (float32, or uint16 q -> lo + q/65535*(hi-lo))",
     0, OpenRecording},
    {"pvd",
     "ParaView collection (File > Open FILE.pvd): one VTK PolyData file per snapshot,\n"
     "STEM/STEM_000000.vtp, ... (binary appended; points, vertex cells, point data\n"
     "velocity, speed (as streamed), particle; field data time, step, sequence),\n"
     "the .pvd rewritten after each snapshot",
     0, PvdWriter::Open},
    {"npz",
     "NumPy archive: positions (frames, n, 3) float32, steps int64, times float64,\n"
     "sequences uint64 (frames,), velocities (frames, n, 3) and speed (frames, n)\n"
     "when streamed; every snapshot must have the first one's particle count",
     0, NpzSnapshotWriter::Open},
    {"ply",
     "one snapshot (--frames 1 implied) as a binary PLY point cloud: x y z [vx vy vz]\n"
     "[speed] floats",
     1, PlyWriter::Open},
};

}  // namespace

const SnapshotFormat* SnapshotFormatFor(const std::string& path) {
  const std::string ext = Extension(path);
  for (const SnapshotFormat& f : kSnapshotFormats) {
    if (ext == f.extension || (ext == "jsonl" && std::string(f.extension) == "ndjson")) return &f;
  }
  return nullptr;
}

std::string SnapshotExtensionList() {
  std::vector<std::string> names;
  for (const SnapshotFormat& f : kSnapshotFormats) names.push_back(absl::StrCat(".", f.extension));
  const std::string last = names.back();
  names.pop_back();
  return absl::StrCat(absl::StrJoin(names, ", "), " or ", last);
}

std::string SnapshotFormatsHelp() {
  std::vector<std::string> lines;
  for (const SnapshotFormat& f : kSnapshotFormats) {
    std::vector<std::string> help = absl::StrSplit(f.help, '\n');
    lines.push_back(absl::StrFormat("  %-7s  %s", absl::StrCat(".", f.extension), help[0]));
    for (size_t k = 1; k < help.size(); ++k) lines.push_back(absl::StrCat("           ", help[k]));
  }
  return absl::StrJoin(lines, "\n");
}

}  // namespace eddy::cli
