#include "client/cli/recording.h"

#include <algorithm>
#include <cstring>
#include <sstream>

#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_split.h"
#include "client/cli/command.h"
#include "client/cli/parse.h"
#include "google/protobuf/util/json_util.h"

namespace eddy::cli {
namespace {

constexpr char kMagic[8] = {'E', 'D', 'D', 'Y', 'R', 'E', 'C', '1'};
constexpr uint32_t kVersion = 1;
constexpr size_t kRecordFixedBytes = 128;

// Little-endian scalar I/O, independent of the host's byte order.
template <typename T>
void PutLe(std::string* out, T value) {
  uint64_t bits = 0;
  std::memcpy(&bits, &value, sizeof(T));
  for (size_t i = 0; i < sizeof(T); ++i)
    out->push_back(static_cast<char>((bits >> (8 * i)) & 0xff));
}

template <typename T>
T GetLe(const char* p) {
  uint64_t bits = 0;
  for (size_t i = 0; i < sizeof(T); ++i) {
    bits |= static_cast<uint64_t>(static_cast<unsigned char>(p[i])) << (8 * i);
  }
  T value;
  std::memcpy(&value, &bits, sizeof(T));
  return value;
}

// Decodes `count` elements of `bytes` (float32 or quantized uint16 in
// [lo[k % lanes], hi[k % lanes]]).
absl::Status DecodeArray(const std::string& bytes, size_t count, bool quantized, const double* lo,
                         const double* hi, int lanes, const char* what, std::vector<float>* out) {
  const size_t element = quantized ? 2 : 4;
  if (bytes.size() != count * element) {
    return absl::DataLossError(absl::StrCat("snapshot ", what, " has ", bytes.size(),
                                            " bytes; expected ", count * element));
  }
  out->resize(count);
  for (size_t k = 0; k < count; ++k) {
    if (quantized) {
      const uint16_t q = GetLe<uint16_t>(bytes.data() + 2 * k);
      const int lane = static_cast<int>(k % lanes);
      (*out)[k] = static_cast<float>(lo[lane] + q / 65535.0 * (hi[lane] - lo[lane]));
    } else {
      (*out)[k] = GetLe<float>(bytes.data() + 4 * k);
    }
  }
  return absl::OkStatus();
}

}  // namespace

absl::StatusOr<DecodedSnapshot> DecodeSnapshot(const v1::Snapshot& s) {
  DecodedSnapshot d;
  const bool quantized = s.encoding() == v1::ENCODING_QUANTIZED16;
  const size_t n = s.particle_count();
  const double lo[3] = {s.bounds().min().x(), s.bounds().min().y(), s.bounds().min().z()};
  const double hi[3] = {s.bounds().max().x(), s.bounds().max().y(), s.bounds().max().z()};
  absl::Status st =
      DecodeArray(s.positions(), 3 * n, quantized, lo, hi, 3, "positions", &d.positions);
  if (!st.ok()) return st;
  if (!s.velocities().empty()) {
    const double vs = s.velocity_scale();
    const double vlo[3] = {-vs, -vs, -vs}, vhi[3] = {vs, vs, vs};
    st = DecodeArray(s.velocities(), 3 * n, quantized, vlo, vhi, 3, "velocities", &d.velocities);
    if (!st.ok()) return st;
  }
  if (!s.speed().empty()) {
    const double slo[1] = {0}, shi[1] = {s.max_speed()};
    st = DecodeArray(s.speed(), n, quantized, slo, shi, 1, "speed", &d.speed);
    if (!st.ok()) return st;
  }
  return d;
}

bool RecordingFormatFor(const std::string& path, RecordingFormat* format) {
  const std::string ext = Extension(path);
  if (ext == "ndjson" || ext == "jsonl") {
    *format = RecordingFormat::kNdjson;
  } else if (ext == "csv") {
    *format = RecordingFormat::kCsv;
  } else if (ext == "bin") {
    *format = RecordingFormat::kBinary;
  } else {
    return false;
  }
  return true;
}

RecordingWriter::RecordingWriter(std::string path, RecordingFormat format)
    : path_(std::move(path)), format_(format) {}

absl::StatusOr<std::unique_ptr<RecordingWriter>> RecordingWriter::Open(const std::string& path) {
  RecordingFormat format;
  if (!RecordingFormatFor(path, &format)) {
    return absl::InvalidArgumentError(
        absl::StrCat("cannot tell the format of '", path, "'; use .ndjson, .csv or .bin"));
  }
  std::unique_ptr<RecordingWriter> w(new RecordingWriter(path, format));
  w->file_.open(path, std::ios::binary | std::ios::trunc);
  if (!w->file_) return absl::UnavailableError(absl::StrCat("cannot open ", path, " for writing"));
  if (format == RecordingFormat::kBinary) {
    std::string header(kMagic, sizeof kMagic);
    PutLe<uint32_t>(&header, kVersion);
    PutLe<uint32_t>(&header, 0);
    w->file_.write(header.data(), static_cast<std::streamsize>(header.size()));
  }
  return w;
}

absl::Status RecordingWriter::Write(const v1::Snapshot& s) {
  switch (format_) {
    case RecordingFormat::kNdjson:
      file_ << ToJson(s) << "\n";
      break;
    case RecordingFormat::kCsv: {
      absl::StatusOr<DecodedSnapshot> d = DecodeSnapshot(s);
      if (!d.ok()) return d.status();
      if (!csv_header_written_) {
        file_ << "sequence,step,time,particle,x,y,z";
        if (!d->velocities.empty()) file_ << ",vx,vy,vz";
        if (!d->speed.empty()) file_ << ",speed";
        file_ << "\n";
        csv_header_written_ = true;
      }
      std::string rows;
      for (size_t i = 0; i < s.particle_count(); ++i) {
        absl::StrAppendFormat(&rows, "%d,%d,%.9g,%d,%.9g,%.9g,%.9g", s.sequence(), s.step(),
                              s.time(), i * s.stride(), d->positions[3 * i],
                              d->positions[3 * i + 1], d->positions[3 * i + 2]);
        if (!d->velocities.empty()) {
          absl::StrAppendFormat(&rows, ",%.9g,%.9g,%.9g", d->velocities[3 * i],
                                d->velocities[3 * i + 1], d->velocities[3 * i + 2]);
        }
        if (!d->speed.empty()) absl::StrAppendFormat(&rows, ",%.9g", d->speed[i]);
        rows += "\n";
      }
      file_ << rows;
      break;
    }
    case RecordingFormat::kBinary: {
      std::string r;
      PutLe<uint64_t>(&r, s.sequence());
      PutLe<int64_t>(&r, s.step());
      PutLe<double>(&r, s.time());
      PutLe<uint64_t>(&r, s.skipped());
      PutLe<uint64_t>(&r, s.total_particles());
      PutLe<uint64_t>(&r, s.stride());
      PutLe<uint32_t>(&r, s.dimension());
      PutLe<uint32_t>(&r, s.particle_count());
      PutLe<uint32_t>(&r, s.encoding() == v1::ENCODING_QUANTIZED16 ? 2 : 1);
      PutLe<uint32_t>(&r, (s.velocities().empty() ? 0u : 1u) | (s.speed().empty() ? 0u : 2u));
      for (const v1::Vec3* v : {&s.bounds().min(), &s.bounds().max()}) {
        PutLe<double>(&r, v->x());
        PutLe<double>(&r, v->y());
        PutLe<double>(&r, v->z());
      }
      PutLe<double>(&r, s.velocity_scale());
      PutLe<double>(&r, s.max_speed());
      r += s.positions();
      r += s.velocities();
      r += s.speed();
      std::string length;
      PutLe<uint32_t>(&length, static_cast<uint32_t>(r.size()));
      file_.write(length.data(), 4);
      file_.write(r.data(), static_cast<std::streamsize>(r.size()));
      break;
    }
  }
  if (!file_) return absl::UnavailableError(absl::StrCat("cannot write ", path_));
  return absl::OkStatus();
}

absl::Status RecordingWriter::Close() {
  file_.close();
  if (file_.fail()) return absl::UnavailableError(absl::StrCat("cannot write ", path_));
  return absl::OkStatus();
}

namespace {

absl::StatusOr<std::vector<RecordedSnapshot>> ReadNdjson(std::istream& in,
                                                         const std::string& path) {
  std::vector<RecordedSnapshot> out;
  std::string line;
  int line_number = 0;
  while (std::getline(in, line)) {
    ++line_number;
    if (line.empty()) continue;
    v1::Snapshot s;
    if (!google::protobuf::util::JsonStringToMessage(line, &s).ok()) {
      return absl::DataLossError(absl::StrCat(path, ":", line_number, ": not a Snapshot"));
    }
    absl::StatusOr<DecodedSnapshot> d = DecodeSnapshot(s);
    if (!d.ok()) return d.status();
    out.push_back({s.sequence(), s.step(), s.time(), s.particle_count(), d->positions});
  }
  return out;
}

absl::StatusOr<std::vector<RecordedSnapshot>> ReadCsv(std::istream& in, const std::string& path) {
  std::vector<RecordedSnapshot> out;
  std::string line;
  if (!std::getline(in, line) || line.rfind("sequence,step,time,particle,x,y,z", 0) != 0) {
    return absl::DataLossError(absl::StrCat(path, ": missing the CSV header"));
  }
  int line_number = 1;
  while (std::getline(in, line)) {
    ++line_number;
    const std::vector<std::string> cells = absl::StrSplit(line, ',');
    uint64_t sequence = 0;
    int64_t step = 0;
    double time = 0, xyz[3];
    if (cells.size() < 7 || !absl::SimpleAtoi(cells[0], &sequence) ||
        !absl::SimpleAtoi(cells[1], &step) || !absl::SimpleAtod(cells[2], &time) ||
        !absl::SimpleAtod(cells[4], &xyz[0]) || !absl::SimpleAtod(cells[5], &xyz[1]) ||
        !absl::SimpleAtod(cells[6], &xyz[2])) {
      return absl::DataLossError(absl::StrCat(path, ":", line_number, ": malformed row"));
    }
    if (out.empty() || out.back().sequence != sequence) {
      out.push_back({sequence, step, time, 0, {}});
    }
    RecordedSnapshot& r = out.back();
    ++r.particle_count;
    for (double v : xyz) r.positions.push_back(static_cast<float>(v));
  }
  return out;
}

// The bytes left in `in` from its position (the stream must be seekable).
uint64_t BytesLeft(std::istream& in) {
  const std::streampos here = in.tellg();
  in.seekg(0, std::ios::end);
  const std::streampos end = in.tellg();
  in.seekg(here);
  return here < 0 || end < here ? 0 : static_cast<uint64_t>(end - here);
}

absl::StatusOr<std::vector<RecordedSnapshot>> ReadBinary(std::istream& in,
                                                         const std::string& path) {
  char header[16];
  if (!in.read(header, 16) || std::memcmp(header, kMagic, 8) != 0 ||
      GetLe<uint32_t>(header + 8) != kVersion) {
    return absl::DataLossError(absl::StrCat(path, ": not an EDDYREC1 version 1 recording"));
  }
  uint64_t left = BytesLeft(in);
  std::vector<RecordedSnapshot> out;
  char length_bytes[4];
  while (in.read(length_bytes, 4)) {
    const uint32_t length = GetLe<uint32_t>(length_bytes);
    if (length < kRecordFixedBytes) {
      return absl::DataLossError(absl::StrCat(path, ": record ", out.size(), " is too short"));
    }
    // Checked before allocating: a corrupt length must not ask for 4 GiB.
    left -= std::min<uint64_t>(left, 4);
    if (length > left) {
      return absl::DataLossError(absl::StrCat(path, ": record ", out.size(), " is truncated"));
    }
    left -= length;
    std::string r(length, '\0');
    if (!in.read(r.data(), length)) {
      return absl::DataLossError(absl::StrCat(path, ": record ", out.size(), " is truncated"));
    }
    v1::Snapshot s;
    const char* p = r.data();
    s.set_sequence(GetLe<uint64_t>(p));
    s.set_step(GetLe<int64_t>(p + 8));
    s.set_time(GetLe<double>(p + 16));
    s.set_skipped(GetLe<uint64_t>(p + 24));
    s.set_total_particles(GetLe<uint64_t>(p + 32));
    s.set_stride(GetLe<uint64_t>(p + 40));
    s.set_dimension(GetLe<uint32_t>(p + 48));
    s.set_particle_count(GetLe<uint32_t>(p + 52));
    const bool quantized = GetLe<uint32_t>(p + 56) == 2;
    s.set_encoding(quantized ? v1::ENCODING_QUANTIZED16 : v1::ENCODING_FLOAT32);
    const uint32_t flags = GetLe<uint32_t>(p + 60);
    v1::Vec3* corners[2] = {s.mutable_bounds()->mutable_min(), s.mutable_bounds()->mutable_max()};
    for (int c = 0; c < 2; ++c) {
      corners[c]->set_x(GetLe<double>(p + 64 + 24 * c));
      corners[c]->set_y(GetLe<double>(p + 72 + 24 * c));
      corners[c]->set_z(GetLe<double>(p + 80 + 24 * c));
    }
    s.set_velocity_scale(GetLe<double>(p + 112));
    s.set_max_speed(GetLe<double>(p + 120));
    const size_t element = quantized ? 2 : 4;
    const size_t triples = static_cast<size_t>(s.particle_count()) * 3 * element;
    const size_t expected = kRecordFixedBytes + triples + ((flags & 1) ? triples : 0) +
                            ((flags & 2) ? s.particle_count() * element : 0);
    if (length != expected) {
      return absl::DataLossError(absl::StrCat(path, ": record ", out.size(), " has ", length,
                                              " bytes; its header implies ", expected));
    }
    s.set_positions(r.substr(kRecordFixedBytes, triples));
    absl::StatusOr<DecodedSnapshot> d = DecodeSnapshot(s);
    if (!d.ok()) return d.status();
    out.push_back({s.sequence(), s.step(), s.time(), s.particle_count(), d->positions});
  }
  return out;
}

}  // namespace

absl::StatusOr<std::vector<RecordedSnapshot>> ReadRecording(const std::string& path) {
  RecordingFormat format;
  if (!RecordingFormatFor(path, &format)) {
    return absl::InvalidArgumentError(absl::StrCat("unknown recording format: ", path));
  }
  std::ifstream in(path, std::ios::binary);
  if (!in) return absl::NotFoundError(absl::StrCat("cannot open ", path));
  return ReadRecording(in, format, path);
}

absl::StatusOr<std::vector<RecordedSnapshot>> ReadRecording(std::istream& in,
                                                            RecordingFormat format,
                                                            const std::string& path) {
  switch (format) {
    case RecordingFormat::kNdjson:
      return ReadNdjson(in, path);
    case RecordingFormat::kCsv:
      return ReadCsv(in, path);
    case RecordingFormat::kBinary:
      return ReadBinary(in, path);
  }
  return absl::InternalError("unreachable");
}

}  // namespace eddy::cli
