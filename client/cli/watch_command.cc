// eddy watch SESSION: subscribe to a session's snapshots, show a live
// status line, optionally record them. Reads as flags -> request -> stream
// (a row, JSON or a record per snapshot) -> summary.

#include <chrono>
#include <memory>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "client/cli/commands.h"
#include "client/cli/parse.h"
#include "client/cli/snapshot_files.h"
#include "client/cli/stream.h"

namespace eddy::cli {
namespace {

struct WatchFlags {
  int64_t frames = 0;
  std::string out_path;
  double rate = 30;
  int64_t stride = 1;
  int64_t max_particles = 0;
  std::string encoding = "float32";
  bool velocities = false;
  bool speed = false;
  int64_t max_message_bytes = 0;
  bool gzip = false;
};

void AddWatchFlags(FlagSet& flags, WatchFlags* f) {
  flags.AddInt("frames", &f->frames, "stop after this many snapshots; 0 = until Ctrl-C");
  flags.AddString("out", &f->out_path,
                  absl::StrCat("record to FILE", SnapshotExtensionList(), " (see above)"), "FILE");
  flags.AddDouble("rate", &f->rate, "at most this many snapshots per second, (0, 1000]", "HZ");
  flags.AddInt("stride", &f->stride, "send particles 0, k, 2k, ...", "K");
  flags.AddInt("max-particles", &f->max_particles, "at most this many particles (0 = all)");
  flags.AddString("encoding", &f->encoding, "float32 or quantized16", "ENC");
  flags.AddBool("velocities", &f->velocities, "include particle velocities");
  flags.AddBool("speed", &f->speed, "include particle speeds");
  flags.AddInt("max-message-bytes", &f->max_message_bytes,
               "receive snapshots in chunks of at most N bytes each (>= 65536; 0 = "
               "eddyd's limit)",
               "N");
  flags.AddBool("gzip", &f->gzip, "ask for gzip-compressed messages");
}

// The --out format (nullptr without --out); a format of one snapshot sets
// --frames 1 when it is not given.
absl::StatusOr<const SnapshotFormat*> CheckWatchOut(WatchFlags* f) {
  if (f->out_path.empty()) return nullptr;
  const SnapshotFormat* format = SnapshotFormatFor(f->out_path);
  if (format == nullptr) {
    return absl::InvalidArgumentError(absl::StrCat(
        "--out: cannot tell the format of '", f->out_path, "'; use ", SnapshotExtensionList()));
  }
  if (format->max_frames > 0 && f->frames == 0) f->frames = format->max_frames;
  if (format->max_frames > 0 && f->frames > format->max_frames) {
    return absl::InvalidArgumentError(absl::StrCat("--out ", f->out_path, " holds ",
                                                   format->max_frames, " snapshot; --frames ",
                                                   f->frames, " asks for more"));
  }
  return format;
}

absl::Status BuildWatchRequest(const FlagSet& flags, const WatchFlags& f, const std::string& id,
                               v1::WatchSessionRequest* request) {
  if (f.frames < 0) {
    return absl::InvalidArgumentError(absl::StrCat("--frames must be >= 0, got ", f.frames));
  }
  absl::StatusOr<v1::Encoding> encoding = ParseEncoding("encoding", f.encoding);
  if (!encoding.ok()) return encoding.status();
  request->set_id(id);
  if (flags.IsSet("rate")) request->set_max_rate_hz(f.rate);
  if (flags.IsSet("stride")) request->set_stride(f.stride);
  if (f.max_particles != 0) request->set_max_particles(f.max_particles);
  request->set_encoding(*encoding);
  request->set_include_velocities(f.velocities);
  request->set_include_speed(f.speed);
  if (f.max_message_bytes != 0) request->set_max_message_bytes(f.max_message_bytes);
  if (f.gzip) request->set_compression(v1::COMPRESSION_GZIP);
  return absl::OkStatus();
}

// What `eddy watch` shows and records of each snapshot: a row (or with
// --json the Snapshot) on stdout unless it records, the record, and a live
// status line.
class SnapshotSink {
 public:
  SnapshotSink(CommandContext& ctx, int64_t frames, std::unique_ptr<SnapshotWriter> writer)
      : ctx_(ctx), frames_(frames), writer_(std::move(writer)) {
    if (rows()) ctx_.out() << "SEQUENCE      STEP     TIME(s)  PARTICLES  SKIPPED  DENSITY_CV\n";
  }

  absl::Status Take(const v1::Snapshot& s) {
    ++received_;
    skipped_ += s.skipped();
    last_step_ = s.step();
    last_time_ = s.time();
    if (ctx_.json()) {
      ctx_.PrintJson(s);
    } else if (rows()) {
      ctx_.ClearStatus();
      ctx_.out() << absl::StrFormat("%8d  %8d  %10.3f  %9d  %7d  %10.4f\n", s.sequence(),
                                    s.step(), s.time(), s.particle_count(), s.skipped(),
                                    s.density_cv())
                 << std::flush;
    }
    if (writer_ != nullptr) {
      if (absl::Status w = writer_->Write(s); !w.ok()) return w;
    }
    const double elapsed =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
    ctx_.Status(
        absl::StrFormat("%s  step %d  t %.3f s  density CV %.4f  %.1f snapshots/s  skipped %d%s",
                        s.session_id(), s.step(), s.time(), s.density_cv(),
                        elapsed > 0 ? received_ / elapsed : 0.0, skipped_,
                        frames_ > 0 ? absl::StrFormat("  [%d/%d]", received_, frames_) : ""));
    return absl::OkStatus();
  }

  // Closes the recording, if any.
  absl::Status Close() { return writer_ == nullptr ? absl::OkStatus() : writer_->Close(); }

  // "5 snapshots in 0.22 s (22.3/s), 0 skipped, last step 145 at t = 1.450 s".
  std::string Summary(const StreamResult& result) const {
    return absl::StrFormat(
        "%d snapshots in %.2f s (%.1f/s), %d skipped, last step %d at t = %.3f s%s%s",
        result.received, result.seconds,
        result.seconds > 0 ? result.received / result.seconds : 0.0, result.skipped, last_step_,
        last_time_, writer_ ? ", recorded to " + writer_->WrittenTo() : "",
        result.interrupted ? " (interrupted)" : "");
  }

 private:
  bool rows() const { return !ctx_.json() && writer_ == nullptr; }

  CommandContext& ctx_;
  const int64_t frames_;
  std::unique_ptr<SnapshotWriter> writer_;
  const std::chrono::steady_clock::time_point start_ = std::chrono::steady_clock::now();
  uint64_t received_ = 0, skipped_ = 0;
  int64_t last_step_ = 0;
  double last_time_ = 0;
};

}  // namespace

int RunWatch(CommandContext& ctx, const Args& args) {
  WatchFlags f;
  FlagSet flags(
      "eddy watch SESSION [flags]",
      "Streams a session's snapshots until --frames or Ctrl-C (which exits 0 after the\n"
      "summary). Prints one row per snapshot (or one JSON Snapshot per line with --json),\n"
      "and on a terminal a live status line on stderr. --out records the stream; the\n"
      "format follows the extension:\n" +
          SnapshotFormatsHelp());
  AddWatchFlags(flags, &f);
  std::string id;
  if (int code = ctx.ParseFlagsAndSession(flags, args, &id); code >= 0) return code;
  absl::StatusOr<const SnapshotFormat*> format = CheckWatchOut(&f);
  if (!format.ok()) return ctx.UsageError(flags, format.status());
  v1::WatchSessionRequest request;
  if (absl::Status s = BuildWatchRequest(flags, f, id, &request); !s.ok()) {
    return ctx.UsageError(flags, s);
  }

  std::unique_ptr<SnapshotWriter> writer;
  if (*format != nullptr) {
    absl::StatusOr<std::unique_ptr<SnapshotWriter>> opened = (*format)->open(f.out_path);
    if (!opened.ok()) return ctx.Failure(opened.status());
    writer = std::move(opened).value();
  }
  SnapshotSink sink(ctx, f.frames, std::move(writer));
  StreamResult result =
      WatchStream(ctx, request, f.frames, [&](const v1::Snapshot& s) { return sink.Take(s); });
  ctx.ClearStatus();
  if (absl::Status c = sink.Close(); !c.ok() && result.local.ok()) result.local = c;
  if (!result.local.ok()) return ctx.Failure(result.local);

  (ctx.json() ? ctx.err() : ctx.out()) << sink.Summary(result) << "\n";
  if (!result.status.ok()) return ctx.RpcError(result.status);
  return kExitOk;
}

}  // namespace eddy::cli
