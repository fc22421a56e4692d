#include "server/store/checkpoint.h"

#include <dirent.h>
#include <fcntl.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <utility>

#include "absl/base/config.h"
#include "absl/strings/escaping.h"
#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/strip.h"
#include "server/sim/particles.h"
#include "xxhash.h"

namespace eddy::store {
namespace {

#if !defined(ABSL_IS_LITTLE_ENDIAN)
#error "the checkpoint format is little-endian and the code writes memory as it is"
#endif

constexpr char kMagic[8] = {'E', 'D', 'D', 'Y', 'C', 'K', 'P', 'T'};
constexpr size_t kHeaderBytes = 64;
constexpr size_t kHeaderHashed = 56;  // the header's checksum covers bytes [0, 56)
constexpr size_t kSectionHeadBytes = 16;
constexpr char kTempSuffix[] = ".tmp";

constexpr uint32_t Tag(const char (&s)[5]) {
  return static_cast<uint32_t>(s[0]) | static_cast<uint32_t>(s[1]) << 8 |
         static_cast<uint32_t>(s[2]) << 16 | static_cast<uint32_t>(s[3]) << 24;
}
std::string TagName(uint32_t tag) {
  std::string s(4, ' ');
  for (int i = 0; i < 4; ++i) s[i] = static_cast<char>((tag >> (8 * i)) & 0xFF);
  return absl::CHexEscape(s);
}
const uint32_t kPositionTags[3] = {Tag("POS0"), Tag("POS1"), Tag("POS2")};
const uint32_t kVelocityTags[3] = {Tag("VEL0"), Tag("VEL1"), Tag("VEL2")};

// The META section.
struct Meta {
  uint32_t dimension;
  uint32_t precision;  // 0 float, 1 double
  uint32_t inertial;
  uint32_t element_bytes;
  int64_t count;
  int64_t step;
  double time;
  int64_t respawned;
  int64_t newton_failures;
  uint64_t snapshots_published;
};
static_assert(sizeof(Meta) == 64, "META is 64 bytes without padding");

struct Section {
  uint32_t tag;
  const void* data;
  size_t size;
};

size_t Padding(size_t n) { return (8 - n % 8) % 8; }

template <typename T>
void Put(unsigned char* at, T value) {
  std::memcpy(at, &value, sizeof(T));
}
template <typename T>
T Get(const char* at) {
  T value;
  std::memcpy(&value, at, sizeof(T));
  return value;
}

uint64_t Hash(const void* data, size_t size) { return XXH3_64bits(data, size); }

// Calls sink(data, size) with the bytes of the file, in order.
template <typename Sink>
void Emit(const SessionCheckpoint& c, Sink&& sink) {
  const SimState& s = c.state;
  Meta meta{};
  meta.dimension = static_cast<uint32_t>(s.dimension);
  meta.precision = s.precision == Precision::kDouble ? 1 : 0;
  meta.inertial = s.inertial ? 1 : 0;
  meta.element_bytes = static_cast<uint32_t>(s.element_bytes());
  meta.count = s.count;
  meta.step = s.step;
  meta.time = s.time;
  meta.respawned = c.respawned;
  meta.newton_failures = c.newton_failures;
  meta.snapshots_published = c.snapshots_published;

  std::vector<Section> sections = {{Tag("IDNT"), c.id.data(), c.id.size()},
                                   {Tag("CONF"), c.config.data(), c.config.size()},
                                   {Tag("META"), &meta, sizeof(meta)}};
  for (int k = 0; k < s.dimension && k < 3; ++k) {
    sections.push_back({kPositionTags[k], s.positions[k].data(), s.positions[k].size()});
  }
  if (s.inertial) {
    for (int k = 0; k < s.dimension && k < 3; ++k) {
      sections.push_back({kVelocityTags[k], s.velocities[k].data(), s.velocities[k].size()});
    }
  }
  sections.push_back({Tag("AGES"), s.ages.data(), s.ages.size()});
  sections.push_back({Tag("GENS"), s.generations.data(), s.generations.size() * sizeof(uint32_t)});

  auto payload = [&sections](auto&& out) {
    static const unsigned char kZeros[8] = {};
    for (const Section& section : sections) {
      unsigned char head[kSectionHeadBytes] = {};
      Put<uint32_t>(head, section.tag);
      Put<uint64_t>(head + 8, section.size);
      out(head, sizeof(head));
      if (section.size > 0) out(section.data, section.size);
      out(kZeros, Padding(section.size));
    }
  };
  XXH3_state_t* state = XXH3_createState();
  XXH3_64bits_reset(state);
  uint64_t payload_bytes = 0;
  payload([&](const void* data, size_t size) {
    XXH3_64bits_update(state, data, size);
    payload_bytes += size;
  });
  const uint64_t payload_hash = XXH3_64bits_digest(state);
  XXH3_freeState(state);

  unsigned char header[kHeaderBytes] = {};
  std::memcpy(header, kMagic, sizeof(kMagic));
  Put<uint32_t>(header + 8, kCheckpointVersion);
  Put<uint32_t>(header + 12, kHeaderBytes);
  Put<uint64_t>(header + 16, payload_bytes);
  Put<uint64_t>(header + 24, payload_hash);
  Put<uint64_t>(header + kHeaderHashed, Hash(header, kHeaderHashed));
  sink(header, sizeof(header));
  payload(sink);
}

absl::Status Corrupt(absl::string_view what) { return absl::DataLossError(what); }

// The header's checks; returns the payload size it announces.
absl::StatusOr<uint64_t> CheckHeader(absl::string_view bytes) {
  if (bytes.size() < sizeof(kMagic) || std::memcmp(bytes.data(), kMagic, sizeof(kMagic)) != 0) {
    return Corrupt("not an eddy checkpoint (no EDDYCKPT magic): a foreign file");
  }
  if (bytes.size() < kHeaderBytes) {
    return Corrupt(absl::StrCat("truncated: ", bytes.size(), " of the header's ", kHeaderBytes,
                                " bytes"));
  }
  const uint32_t version = Get<uint32_t>(bytes.data() + 8);
  if (version != kCheckpointVersion) {
    return Corrupt(absl::StrCat("checkpoint format version ", version, "; this eddyd reads version ",
                                kCheckpointVersion));
  }
  if (Get<uint64_t>(bytes.data() + kHeaderHashed) != Hash(bytes.data(), kHeaderHashed)) {
    return Corrupt("header checksum mismatch (corrupt header)");
  }
  const uint32_t header_bytes = Get<uint32_t>(bytes.data() + 12);
  if (header_bytes != kHeaderBytes) {
    return Corrupt(absl::StrCat("header size ", header_bytes, ", expected ", kHeaderBytes));
  }
  for (size_t i = 32; i < kHeaderHashed; ++i) {
    if (bytes[i] != 0) return Corrupt("the header's reserved bytes are not zero");
  }
  return Get<uint64_t>(bytes.data() + 16);
}

// The payload's size against the one the header announces.
absl::Status CheckPayloadSize(uint64_t have, uint64_t announced) {
  if (have < announced) {
    return Corrupt(absl::StrCat("truncated: the header announces ", announced,
                                " payload bytes, the file has ", have));
  }
  if (have > announced) {
    return Corrupt(absl::StrCat(have - announced, " trailing bytes after the ", announced,
                                " payload bytes the header announces"));
  }
  return absl::OkStatus();
}

// Walks the sections of a checked payload.
class SectionReader {
 public:
  explicit SectionReader(absl::string_view payload) : rest_(payload) {}

  absl::StatusOr<absl::string_view> Next(uint32_t tag) {
    if (rest_.size() < kSectionHeadBytes) {
      return Corrupt(absl::StrCat("section ", TagName(tag), " is missing"));
    }
    const uint32_t got = Get<uint32_t>(rest_.data());
    if (got != tag) {
      return Corrupt(absl::StrCat("section \"", TagName(got), "\" where \"", TagName(tag),
                                  "\" belongs"));
    }
    const uint64_t size = Get<uint64_t>(rest_.data() + 8);
    const uint64_t room = rest_.size() - kSectionHeadBytes;
    if (Get<uint32_t>(rest_.data() + 4) != 0 || size > room || Padding(size) > room - size) {
      return Corrupt(absl::StrCat("section ", TagName(tag), " announces ", size,
                                  " bytes; the payload has ", room, " left"));
    }
    absl::string_view data = rest_.substr(kSectionHeadBytes, size);
    // Zero padding: one byte sequence per checkpoint (encode(decode(f)) = f).
    for (char c : rest_.substr(kSectionHeadBytes + size, Padding(size))) {
      if (c != 0) return Corrupt(absl::StrCat("section ", TagName(tag), " has non-zero padding"));
    }
    rest_.remove_prefix(kSectionHeadBytes + size + Padding(size));
    return data;
  }

  // A section of exactly `size` bytes.
  absl::StatusOr<absl::string_view> Next(uint32_t tag, uint64_t size) {
    absl::StatusOr<absl::string_view> data = Next(tag);
    if (data.ok() && data->size() != size) {
      return Corrupt(absl::StrCat("section ", TagName(tag), " has ", data->size(),
                                  " bytes; the META values make it ", size));
    }
    return data;
  }

  bool done() const { return rest_.empty(); }

 private:
  absl::string_view rest_;
};

std::vector<unsigned char> Bytes(absl::string_view s) {
  return std::vector<unsigned char>(s.begin(), s.end());
}

absl::Status ErrnoError(int error, absl::string_view what, absl::string_view path) {
  return absl::ErrnoToStatus(error, absl::StrCat(what, " ", path));
}

// Writes to a file descriptor through a buffer; keeps the first error.
class FileSink {
 public:
  FileSink(int fd, std::string path) : fd_(fd), path_(std::move(path)) { buffer_.reserve(kBuffer); }

  void operator()(const void* data, size_t size) {
    if (!status_.ok()) return;
    if (buffer_.size() + size > kBuffer) Flush();
    if (size >= kBuffer) {
      WriteAll(static_cast<const char*>(data), size);
    } else {
      buffer_.append(static_cast<const char*>(data), size);
    }
  }
  void Flush() {
    if (!buffer_.empty()) WriteAll(buffer_.data(), buffer_.size());
    buffer_.clear();
  }
  const absl::Status& status() const { return status_; }
  int64_t written() const { return written_; }

 private:
  static constexpr size_t kBuffer = 1 << 20;

  void WriteAll(const char* data, size_t size) {
    while (size > 0 && status_.ok()) {
      const ssize_t n = ::write(fd_, data, std::min<size_t>(size, 1 << 30));
      if (n < 0 && errno == EINTR) continue;
      if (n < 0) {
        status_ = ErrnoError(errno, "cannot write", path_);
        return;
      }
      data += n;
      size -= static_cast<size_t>(n);
      written_ += n;
    }
  }

  const int fd_;
  const std::string path_;
  std::string buffer_;
  absl::Status status_;
  int64_t written_ = 0;
};

bool IsCheckpointName(absl::string_view name) {
  return name.size() > std::strlen(kCheckpointSuffix) && absl::EndsWith(name, kCheckpointSuffix) &&
         !absl::StrContains(name, '/') && name[0] != '.';
}

// Appends up to `n` bytes of `fd` to *out (fewer at the end of the file).
absl::Status ReadUpTo(int fd, uint64_t n, const std::string& path, std::string* out) {
  const size_t start = out->size();
  out->resize(start + n);
  size_t got = 0;
  while (got < n) {
    const ssize_t r = ::read(fd, &(*out)[start + got], std::min<uint64_t>(n - got, 1 << 30));
    if (r < 0 && errno == EINTR) continue;
    if (r < 0) return ErrnoError(errno, "cannot read", path);
    if (r == 0) break;
    got += static_cast<size_t>(r);
  }
  out->resize(start + got);
  return absl::OkStatus();
}

}  // namespace

std::string EncodeCheckpoint(const SessionCheckpoint& checkpoint) {
  std::string out;
  Emit(checkpoint, [&out](const void* data, size_t size) {
    out.append(static_cast<const char*>(data), size);
  });
  return out;
}

absl::StatusOr<SessionCheckpoint> DecodeCheckpoint(absl::string_view bytes) {
  absl::StatusOr<uint64_t> payload_bytes = CheckHeader(bytes);
  if (!payload_bytes.ok()) return payload_bytes.status();
  if (absl::Status size = CheckPayloadSize(bytes.size() - kHeaderBytes, *payload_bytes);
      !size.ok()) {
    return size;
  }
  const absl::string_view payload = bytes.substr(kHeaderBytes);
  if (Get<uint64_t>(bytes.data() + 24) != Hash(payload.data(), payload.size())) {
    return Corrupt("payload checksum mismatch (corrupt)");
  }

  SessionCheckpoint c;
  SectionReader reader(payload);
  absl::StatusOr<absl::string_view> id = reader.Next(Tag("IDNT"));
  if (!id.ok()) return id.status();
  c.id = std::string(*id);
  absl::StatusOr<absl::string_view> config = reader.Next(Tag("CONF"));
  if (!config.ok()) return config.status();
  c.config = std::string(*config);
  absl::StatusOr<absl::string_view> meta_bytes = reader.Next(Tag("META"), sizeof(Meta));
  if (!meta_bytes.ok()) return meta_bytes.status();
  const Meta meta = Get<Meta>(meta_bytes->data());
  if (meta.dimension != 2 && meta.dimension != 3) {
    return Corrupt(absl::StrCat("META dimension ", meta.dimension, " is not 2 or 3"));
  }
  if (meta.precision > 1 || meta.element_bytes != (meta.precision == 1 ? 8u : 4u)) {
    return Corrupt(absl::StrCat("META precision ", meta.precision, " with ", meta.element_bytes,
                                "-byte elements"));
  }
  if (meta.inertial > 1) return Corrupt(absl::StrCat("META inertial ", meta.inertial));
  if (meta.count < 1 || meta.count > kMaxParticlesPerSystem) {
    return Corrupt(absl::StrCat("META count ", meta.count, " is out of range [1, ",
                                kMaxParticlesPerSystem, "]"));
  }
  if (meta.step < 0 || !std::isfinite(meta.time) || meta.respawned < 0 ||
      meta.newton_failures < 0) {
    return Corrupt(absl::StrCat("META step ", meta.step, ", time ", meta.time, ", counters ",
                                meta.respawned, "/", meta.newton_failures, " are invalid"));
  }
  c.respawned = meta.respawned;
  c.newton_failures = meta.newton_failures;
  c.snapshots_published = meta.snapshots_published;
  SimState& s = c.state;
  s.step = meta.step;
  s.time = meta.time;
  s.dimension = static_cast<int>(meta.dimension);
  s.precision = meta.precision == 1 ? Precision::kDouble : Precision::kFloat;
  s.inertial = meta.inertial == 1;
  s.count = meta.count;
  const uint64_t array_bytes = static_cast<uint64_t>(meta.count) * meta.element_bytes;
  for (int k = 0; k < s.dimension; ++k) {
    absl::StatusOr<absl::string_view> a = reader.Next(kPositionTags[k], array_bytes);
    if (!a.ok()) return a.status();
    s.positions[k] = Bytes(*a);
  }
  if (s.inertial) {
    for (int k = 0; k < s.dimension; ++k) {
      absl::StatusOr<absl::string_view> a = reader.Next(kVelocityTags[k], array_bytes);
      if (!a.ok()) return a.status();
      s.velocities[k] = Bytes(*a);
    }
  }
  absl::StatusOr<absl::string_view> ages = reader.Next(Tag("AGES"), array_bytes);
  if (!ages.ok()) return ages.status();
  s.ages = Bytes(*ages);
  absl::StatusOr<absl::string_view> gens =
      reader.Next(Tag("GENS"), static_cast<uint64_t>(meta.count) * sizeof(uint32_t));
  if (!gens.ok()) return gens.status();
  s.generations.resize(static_cast<size_t>(meta.count));
  std::memcpy(s.generations.data(), gens->data(), gens->size());
  if (!reader.done()) return Corrupt("bytes after the last section (GENS)");
  return c;
}

std::string CheckpointFileName(absl::string_view id) {
  std::string name;
  for (char ch : id) {
    const unsigned char u = static_cast<unsigned char>(ch);
    if (std::isalnum(u) || ch == '-' || (ch == '.' && !name.empty())) {
      name.push_back(ch);
    } else if (ch == '/') {
      name.push_back('@');
    } else {
      absl::StrAppendFormat(&name, "%%%02X", u);
    }
  }
  return absl::StrCat(name, kCheckpointSuffix);
}

absl::StatusOr<std::unique_ptr<CheckpointDir>> CheckpointDir::Open(const std::string& path) {
  if (path.empty()) return absl::InvalidArgumentError("the state directory path is empty");
  for (const std::string& dir : {path, absl::StrCat(path, "/quarantine")}) {
    if (::mkdir(dir.c_str(), 0755) != 0 && errno != EEXIST) {
      return ErrnoError(errno, "cannot create the directory", dir);
    }
    struct stat st;
    if (::stat(dir.c_str(), &st) != 0) return ErrnoError(errno, "cannot stat", dir);
    if (!S_ISDIR(st.st_mode)) {
      return absl::FailedPreconditionError(absl::StrCat(dir, " exists and is not a directory"));
    }
  }
  const std::string lock_path = absl::StrCat(path, "/LOCK");
  const int fd = ::open(lock_path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
  if (fd < 0) return ErrnoError(errno, "cannot open the lock file", lock_path);
  if (::flock(fd, LOCK_EX | LOCK_NB) != 0) {
    const int error = errno;
    char pid[32] = {};
    const ssize_t n = ::pread(fd, pid, sizeof(pid) - 1, 0);
    ::close(fd);
    if (error == EWOULDBLOCK) {
      return absl::FailedPreconditionError(absl::StrCat(
          "the state directory ", path, " is in use by another eddyd (pid ",
          n > 0 ? absl::StripAsciiWhitespace(pid) : "unknown", " holds ", lock_path, ")"));
    }
    return ErrnoError(error, "cannot lock", lock_path);
  }
  const std::string pid = absl::StrCat(::getpid(), "\n");
  if (::ftruncate(fd, 0) != 0 || ::pwrite(fd, pid.data(), pid.size(), 0) < 0) {
    const int error = errno;
    ::close(fd);
    return ErrnoError(error, "cannot write the lock file", lock_path);
  }
  std::unique_ptr<CheckpointDir> dir(new CheckpointDir(path, fd));
  // Temporary files are writes that never completed: never a checkpoint.
  if (DIR* d = ::opendir(path.c_str())) {
    std::vector<std::string> stale;
    while (const dirent* e = ::readdir(d)) {
      const absl::string_view name = e->d_name;
      if (absl::EndsWith(name, absl::StrCat(kCheckpointSuffix, kTempSuffix))) {
        stale.emplace_back(name);
      }
    }
    ::closedir(d);
    for (const std::string& name : stale) ::unlink(absl::StrCat(path, "/", name).c_str());
    dir->removed_temporaries_ = std::move(stale);
  }
  return dir;
}

CheckpointDir::~CheckpointDir() { ::close(lock_fd_); }

absl::StatusOr<std::vector<std::string>> CheckpointDir::List() const {
  DIR* d = ::opendir(path_.c_str());
  if (d == nullptr) return ErrnoError(errno, "cannot list", path_);
  std::vector<std::string> names;
  while (const dirent* e = ::readdir(d)) {
    if (!IsCheckpointName(e->d_name)) continue;
    struct stat st;
    const std::string full = absl::StrCat(path_, "/", e->d_name);
    if (::stat(full.c_str(), &st) == 0 && S_ISREG(st.st_mode)) names.emplace_back(e->d_name);
  }
  ::closedir(d);
  std::sort(names.begin(), names.end());
  return names;
}

absl::StatusOr<SessionCheckpoint> CheckpointDir::Read(const std::string& name) const {
  if (!IsCheckpointName(name)) {
    return absl::InvalidArgumentError(absl::StrCat("\"", name, "\" is not a checkpoint name"));
  }
  const std::string path = absl::StrCat(path_, "/", name);
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) return ErrnoError(errno, "cannot open", path);
  // The header first, and the size it announces against the file's: a
  // foreign or damaged file is refused without reading the rest of it.
  std::string bytes;
  struct stat st;
  absl::Status status = ::fstat(fd, &st) == 0 ? ReadUpTo(fd, kHeaderBytes, path, &bytes)
                                              : ErrnoError(errno, "cannot stat", path);
  absl::StatusOr<uint64_t> payload = status.ok() ? CheckHeader(bytes) : status;
  if (payload.ok()) {
    status = CheckPayloadSize(static_cast<uint64_t>(st.st_size) - kHeaderBytes, *payload);
    if (status.ok()) status = ReadUpTo(fd, *payload, path, &bytes);
  } else {
    status = payload.status();
  }
  ::close(fd);
  if (!status.ok()) return status;
  absl::StatusOr<SessionCheckpoint> c = DecodeCheckpoint(bytes);
  if (!c.ok()) return c.status();
  if (CheckpointFileName(c->id) != name) {
    return Corrupt(absl::StrCat("the file holds session ", absl::CHexEscape(c->id),
                                ", whose checkpoint is named ", CheckpointFileName(c->id)));
  }
  return c;
}

absl::Status CheckpointDir::SyncDir() const {
  const int fd = ::open(path_.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (fd < 0) return ErrnoError(errno, "cannot open", path_);
  const int rc = ::fsync(fd);
  const int error = errno;
  ::close(fd);
  if (rc != 0) return ErrnoError(error, "cannot fsync", path_);
  return absl::OkStatus();
}

absl::StatusOr<int64_t> CheckpointDir::Write(const SessionCheckpoint& checkpoint) {
  const std::string path = absl::StrCat(path_, "/", CheckpointFileName(checkpoint.id));
  const std::string temp = absl::StrCat(path, kTempSuffix);
  const int fd = ::open(temp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) return ErrnoError(errno, "cannot create", temp);
  FileSink sink(fd, temp);
  Emit(checkpoint, sink);
  sink.Flush();
  absl::Status status = sink.status();
  if (status.ok() && ::fsync(fd) != 0) status = ErrnoError(errno, "cannot fsync", temp);
  if (::close(fd) != 0 && status.ok()) status = ErrnoError(errno, "cannot close", temp);
  if (status.ok() && ::rename(temp.c_str(), path.c_str()) != 0) {
    status = ErrnoError(errno, absl::StrCat("cannot rename ", temp, " to"), path);
  }
  if (!status.ok()) {
    ::unlink(temp.c_str());
    return status;
  }
  // The rename is durable once the directory is.
  if (absl::Status synced = SyncDir(); !synced.ok()) return synced;
  return sink.written();
}

int64_t CheckpointDir::FileBytes(absl::string_view id) const {
  struct stat st;
  const std::string path = absl::StrCat(path_, "/", CheckpointFileName(id));
  return ::stat(path.c_str(), &st) == 0 ? static_cast<int64_t>(st.st_size) : -1;
}

absl::Status CheckpointDir::Remove(absl::string_view id) {
  const std::string path = absl::StrCat(path_, "/", CheckpointFileName(id));
  if (::unlink(path.c_str()) != 0 && errno != ENOENT) {
    return ErrnoError(errno, "cannot remove", path);
  }
  ::unlink(absl::StrCat(path, kTempSuffix).c_str());
  return SyncDir();
}

absl::StatusOr<std::string> CheckpointDir::Quarantine(const std::string& name) {
  const std::string from = absl::StrCat(path_, "/", name);
  std::string to = absl::StrCat(path_, "/quarantine/", name);
  struct stat st;
  for (int i = 1; ::lstat(to.c_str(), &st) == 0; ++i) {
    to = absl::StrCat(path_, "/quarantine/", name, ".", i);
  }
  if (::rename(from.c_str(), to.c_str()) != 0) {
    return ErrnoError(errno, absl::StrCat("cannot move ", from, " to"), to);
  }
  if (absl::Status synced = SyncDir(); !synced.ok()) return synced;
  return to;
}

}  // namespace eddy::store
