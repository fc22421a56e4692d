#include "client/web/http_api.h"

#include <chrono>
#include <cmath>
#include <utility>

#include "absl/strings/ascii.h"
#include "absl/strings/match.h"
#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_split.h"
#include "client/web/embedded_assets.h"
#include "client/web/json.h"
#include "eddy/v1/sessions.grpc.pb.h"
#include "google/protobuf/util/json_util.h"
#include "grpcpp/grpcpp.h"

namespace eddy::web {
namespace {

constexpr auto kCallDeadline = std::chrono::seconds(5);
constexpr size_t kMaxIdBytes = 256;  // sessions.proto: ids are at most 256 bytes

absl::Status FromGrpc(const grpc::Status& s) {
  return absl::Status(static_cast<absl::StatusCode>(s.error_code()), s.error_message());
}

HttpReply JsonReply(std::string body) {
  HttpReply reply;
  reply.body = std::move(body);
  return reply;
}

HttpReply SessionReply(const google::protobuf::Message& message) {
  google::protobuf::util::JsonPrintOptions options;
  options.preserve_proto_field_names = true;
  options.always_print_primitive_fields = true;
  std::string json;
  const auto printed = google::protobuf::util::MessageToJsonString(message, &json, options);
  if (!printed.ok()) return ErrorReply(absl::InternalError(std::string(printed.message())));
  return JsonReply(std::move(json));
}

void SetDeadline(grpc::ClientContext* context) {
  context->set_deadline(std::chrono::system_clock::now() + kCallDeadline);
}

int HexDigit(char c) {
  if (c >= '0' && c <= '9') return c - '0';
  c = absl::ascii_tolower(c);
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  return -1;
}

absl::StatusOr<std::string> PercentDecode(absl::string_view text, bool plus_is_space) {
  std::string out;
  out.reserve(text.size());
  for (size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if (c == '+' && plus_is_space) {
      out += ' ';
    } else if (c == '%') {
      const int hi = i + 2 < text.size() ? HexDigit(text[i + 1]) : -1;
      const int lo = i + 2 < text.size() ? HexDigit(text[i + 2]) : -1;
      if (hi < 0 || lo < 0) {
        return absl::InvalidArgumentError(
            absl::StrCat("bad %-escape at byte ", i, " of ", JsonString(text)));
      }
      out += static_cast<char>(hi * 16 + lo);
      i += 2;
    } else {
      out += c;
    }
  }
  return out;
}

// The session id parameter: present, at most 256 bytes.
absl::StatusOr<std::string> RequireId(const Params& params) {
  auto it = params.find("id");
  if (it == params.end() || it->second.empty()) {
    return absl::InvalidArgumentError("parameter id (the session id) is missing");
  }
  if (it->second.size() > kMaxIdBytes) {
    return absl::InvalidArgumentError(
        absl::StrCat("parameter id has ", it->second.size(), " bytes; at most 256"));
  }
  return it->second;
}

// An optional number parameter in [lo, hi]; `fallback` when absent.
absl::StatusOr<double> NumberParam(const Params& params, const std::string& name, double lo,
                                   double hi, double fallback) {
  auto it = params.find(name);
  if (it == params.end() || it->second.empty()) return fallback;
  double value = 0;
  if (!absl::SimpleAtod(it->second, &value) || !std::isfinite(value) || value < lo || value > hi) {
    return absl::InvalidArgumentError(absl::StrCat("parameter ", name, "=\"", it->second,
                                                   "\": want a number in [", lo, ", ", hi, "]"));
  }
  return value;
}

absl::StatusOr<int64_t> IntParam(const Params& params, const std::string& name, int64_t lo,
                                 int64_t hi, int64_t fallback) {
  auto it = params.find(name);
  if (it == params.end() || it->second.empty()) return fallback;
  int64_t value = 0;
  if (!absl::SimpleAtoi(it->second, &value) || value < lo || value > hi) {
    return absl::InvalidArgumentError(absl::StrCat("parameter ", name, "=\"", it->second,
                                                   "\": want an integer in [", lo, ", ", hi, "]"));
  }
  return value;
}

#define EDDY_WEB_ASSIGN_OR_REPLY(lhs, expr)                 \
  auto lhs##_or = (expr);                                   \
  if (!lhs##_or.ok()) return ErrorReply(lhs##_or.status()); \
  auto lhs = *std::move(lhs##_or)

const char* ContentType(absl::string_view name) {
  if (absl::EndsWith(name, ".html")) return "text/html; charset=utf-8";
  if (absl::EndsWith(name, ".js")) return "text/javascript; charset=utf-8";
  if (absl::EndsWith(name, ".css")) return "text/css; charset=utf-8";
  if (absl::EndsWith(name, ".png")) return "image/png";
  return "application/octet-stream";
}

}  // namespace

absl::StatusOr<Params> ParseParams(absl::string_view encoded) {
  Params params;
  for (absl::string_view pair : absl::StrSplit(encoded, '&', absl::SkipEmpty())) {
    const size_t eq = pair.find('=');
    absl::StatusOr<std::string> name = PercentDecode(pair.substr(0, eq), true);
    if (!name.ok()) return name.status();
    absl::StatusOr<std::string> value =
        eq == absl::string_view::npos ? std::string() : PercentDecode(pair.substr(eq + 1), true);
    if (!value.ok()) return value.status();
    params[*name] = *std::move(value);
  }
  return params;
}

absl::Status SplitTarget(absl::string_view target, std::string* path, Params* params) {
  const size_t q = target.find('?');
  absl::StatusOr<std::string> decoded = PercentDecode(target.substr(0, q), false);
  if (!decoded.ok()) return decoded.status();
  *path = *std::move(decoded);
  if (q == absl::string_view::npos) return absl::OkStatus();
  absl::StatusOr<Params> parsed = ParseParams(target.substr(q + 1));
  if (!parsed.ok()) return parsed.status();
  *params = *std::move(parsed);
  return absl::OkStatus();
}

absl::StatusOr<WatchOptions> ParseWatchOptions(const Params& params) {
  WatchOptions options;
  absl::StatusOr<std::string> id = RequireId(params);
  if (!id.ok()) return id.status();
  options.session = *std::move(id);
  absl::StatusOr<double> rate = NumberParam(params, "rate", 0, 1000, 30);
  if (!rate.ok()) return rate.status();
  if (*rate <= 0)
    return absl::InvalidArgumentError("parameter rate=\"0\": want a number in (0, 1000]");
  options.max_rate_hz = *rate;
  absl::StatusOr<int64_t> cap = IntParam(params, "max_particles", 0, 1000000000, 0);
  if (!cap.ok()) return cap.status();
  options.max_particles = *cap;
  auto encoding = params.find("encoding");
  if (encoding != params.end() && encoding->second != "quantized16" &&
      encoding->second != "float32") {
    return absl::InvalidArgumentError(absl::StrCat(
        "parameter encoding=", JsonString(encoding->second), ": want float32 or quantized16"));
  }
  options.quantized = encoding == params.end() || encoding->second == "quantized16";
  return options;
}

int HttpStatusFor(absl::StatusCode code) {
  switch (code) {
    case absl::StatusCode::kOk:
      return 200;
    case absl::StatusCode::kInvalidArgument:
    case absl::StatusCode::kOutOfRange:
      return 400;
    case absl::StatusCode::kUnauthenticated:
      return 401;
    case absl::StatusCode::kPermissionDenied:
      return 403;
    case absl::StatusCode::kNotFound:
      return 404;
    case absl::StatusCode::kAlreadyExists:
    case absl::StatusCode::kFailedPrecondition:
    case absl::StatusCode::kAborted:
      return 409;
    case absl::StatusCode::kResourceExhausted:
      return 429;
    case absl::StatusCode::kUnimplemented:
      return 501;
    case absl::StatusCode::kUnavailable:
    case absl::StatusCode::kCancelled:
      return 502;
    case absl::StatusCode::kDeadlineExceeded:
      return 504;
    default:
      return 500;
  }
}

HttpReply ErrorReply(const absl::Status& status) {
  HttpReply reply;
  reply.status = HttpStatusFor(status.code());
  reply.body = ErrorJson(status);
  return reply;
}

HttpApi::HttpApi(EddydChannels* channels, std::function<std::string()> stats)
    : channels_(channels), stats_(std::move(stats)) {}

HttpReply HttpApi::Handle(absl::string_view method, absl::string_view target,
                          absl::string_view body) {
  std::string path;
  Params params;
  if (absl::Status split = SplitTarget(target, &path, &params); !split.ok()) {
    return ErrorReply(split);
  }
  const bool get = method == "GET";
  const bool post = method == "POST";
  if (post && !body.empty()) {
    absl::StatusOr<Params> form = ParseParams(body);
    if (!form.ok()) return ErrorReply(form.status());
    for (auto& [name, value] : *form) params.emplace(name, value);  // the query wins
  }
  auto only = [&](bool allowed, auto&& handler) -> HttpReply {
    if (!allowed) {
      HttpReply reply =
          ErrorReply(absl::InvalidArgumentError(absl::StrCat(method, " is not allowed on ", path)));
      reply.status = 405;
      return reply;
    }
    return handler();
  };

  if (path == "/" || path == "/index.html") return only(get, [&] { return Asset("index.html"); });
  if (absl::StartsWith(path, "/sessions/") && path.size() > 10) {
    return only(get, [&] { return Asset("viewer.html"); });
  }
  if (absl::StartsWith(path, "/assets/")) {
    return only(get, [&] { return Asset(absl::string_view(path).substr(8)); });
  }
  if (path == "/favicon.ico") return HttpReply{204, "image/x-icon", ""};
  if (path == "/healthz") {
    return only(get, [&] { return HttpReply{200, "text/plain; charset=utf-8", "ok\n"}; });
  }
  if (path == "/api/sessions") {
    if (post) return CreateSession(params);
    return only(get, [&] { return ListSessions(); });
  }
  if (path == "/api/session") return only(get, [&] { return GetSession(params); });
  if (path == "/api/session/update") return only(post, [&] { return UpdateSession(params); });
  if (path == "/api/session/step") return only(post, [&] { return StepSession(params); });
  if (path == "/api/stats") return only(get, [&] { return JsonReply(stats_()); });
  if (path == "/ws") {
    return ErrorReply(absl::InvalidArgumentError("/ws wants a WebSocket upgrade request"));
  }
  return ErrorReply(absl::NotFoundError(absl::StrCat("no such page: ", path)));
}

HttpReply HttpApi::Asset(absl::string_view name) {
  const EmbeddedAsset* asset = FindAsset(name);
  if (asset == nullptr)
    return ErrorReply(absl::NotFoundError(absl::StrCat("no such file: ", name)));
  HttpReply reply;
  reply.content_type = ContentType(name);
  reply.body.assign(reinterpret_cast<const char*>(asset->data), asset->size);
  return reply;
}

HttpReply HttpApi::ListSessions() {
  std::unique_ptr<v1::Sessions::Stub> stub = v1::Sessions::NewStub(channels_->Stateless());
  grpc::ClientContext context;
  SetDeadline(&context);
  v1::ListSessionsResponse response;
  const grpc::Status status = stub->ListSessions(&context, v1::ListSessionsRequest(), &response);
  if (!status.ok()) return ErrorReply(FromGrpc(status));
  return SessionReply(response);
}

HttpReply HttpApi::CreateSession(const Params& params) {
  EDDY_WEB_ASSIGN_OR_REPLY(particles, IntParam(params, "particles", 1, 100000000, 20000));
  EDDY_WEB_ASSIGN_OR_REPLY(dimension, IntParam(params, "dimension", 2, 3, 3));
  EDDY_WEB_ASSIGN_OR_REPLY(rate, NumberParam(params, "target_rate", 0, 1e6, 60));
  EDDY_WEB_ASSIGN_OR_REPLY(seed, IntParam(params, "seed", 0, INT64_MAX, 0));
  std::string obstacle = "none";
  if (auto it = params.find("obstacle"); it != params.end() && !it->second.empty()) {
    obstacle = it->second;
  }
  if (obstacle != "none" && obstacle != "sphere" && obstacle != "box") {
    return ErrorReply(absl::InvalidArgumentError(
        absl::StrCat("parameter obstacle=", JsonString(obstacle), ": want none, sphere or box")));
  }
  v1::CreateSessionRequest request;
  v1::SessionConfig* config = request.mutable_config();
  config->set_particle_count(particles);
  if (rate > 0) config->set_target_rate(rate);
  v1::FieldSpec* field = config->mutable_field();
  field->set_dimension(static_cast<int32_t>(dimension));
  // One curl-noise term as the default field has (frequency 0.5), so that
  // a seed and an obstacle can be given.
  v1::FieldTerm* term = field->add_terms();
  term->set_kind(v1::FIELD_KIND_CURL_NOISE);
  term->mutable_curl()->set_seed(static_cast<uint64_t>(seed));
  term->mutable_curl()->mutable_fbm()->set_frequency(0.5);
  if (obstacle != "none") {
    v1::Shape* shape = term->mutable_curl()->mutable_obstacles()->add_shapes();
    if (obstacle == "sphere") {
      shape->set_kind(v1::SHAPE_KIND_SPHERE);
      shape->set_radius(0.6);
    } else {
      shape->set_kind(v1::SHAPE_KIND_BOX);
      shape->mutable_half_extents()->set_x(0.5);
      shape->mutable_half_extents()->set_y(0.5);
      shape->mutable_half_extents()->set_z(dimension == 3 ? 0.5 : 1);
    }
  }
  // Particles fill the domain, so the flow around an obstacle shows.
  config->mutable_emitter()->set_kind(v1::EMITTER_KIND_BOX);
  v1::Vec3* half = config->mutable_emitter()->mutable_half_extents();
  half->set_x(2);
  half->set_y(2);
  half->set_z(dimension == 3 ? 2 : 0);

  std::unique_ptr<v1::Sessions::Stub> stub = v1::Sessions::NewStub(channels_->Stateless());
  grpc::ClientContext context;
  SetDeadline(&context);
  v1::Session session;
  const grpc::Status status = stub->CreateSession(&context, request, &session);
  if (!status.ok()) return ErrorReply(FromGrpc(status));
  return SessionReply(session);
}

HttpReply HttpApi::GetSession(const Params& params) {
  EDDY_WEB_ASSIGN_OR_REPLY(id, RequireId(params));
  std::unique_ptr<v1::Sessions::Stub> stub = v1::Sessions::NewStub(channels_->ForSession(id));
  grpc::ClientContext context;
  SetDeadline(&context);
  v1::GetSessionRequest request;
  request.set_id(id);
  v1::Session session;
  const grpc::Status status = stub->GetSession(&context, request, &session);
  if (!status.ok()) return ErrorReply(FromGrpc(status));
  return SessionReply(session);
}

HttpReply HttpApi::UpdateSession(const Params& params) {
  EDDY_WEB_ASSIGN_OR_REPLY(id, RequireId(params));
  v1::UpdateSessionRequest request;
  request.set_id(id);
  if (auto it = params.find("run_state"); it != params.end() && !it->second.empty()) {
    if (it->second == "paused") {
      request.set_run_state(v1::RUN_STATE_PAUSED);
    } else if (it->second == "running") {
      request.set_run_state(v1::RUN_STATE_RUNNING);
    } else if (it->second == "fast") {
      request.set_run_state(v1::RUN_STATE_AS_FAST_AS_POSSIBLE);
    } else {
      return ErrorReply(absl::InvalidArgumentError(absl::StrCat(
          "parameter run_state=", JsonString(it->second), ": want paused, running or fast")));
    }
  }
  if (params.count("target_rate") != 0) {
    EDDY_WEB_ASSIGN_OR_REPLY(rate, NumberParam(params, "target_rate", 0, 1e6, 60));
    request.set_target_rate(rate);  // eddyd rejects 0 with its own message
  }
  std::unique_ptr<v1::Sessions::Stub> stub = v1::Sessions::NewStub(channels_->ForSession(id));
  grpc::ClientContext context;
  SetDeadline(&context);
  v1::Session session;
  const grpc::Status status = stub->UpdateSession(&context, request, &session);
  if (!status.ok()) return ErrorReply(FromGrpc(status));
  return SessionReply(session);
}

HttpReply HttpApi::StepSession(const Params& params) {
  EDDY_WEB_ASSIGN_OR_REPLY(id, RequireId(params));
  EDDY_WEB_ASSIGN_OR_REPLY(steps, IntParam(params, "steps", 1, 10000000, 1));
  std::unique_ptr<v1::Sessions::Stub> stub = v1::Sessions::NewStub(channels_->ForSession(id));
  grpc::ClientContext context;
  SetDeadline(&context);
  v1::StepSessionRequest request;
  request.set_id(id);
  request.set_steps(steps);
  v1::Session session;
  const grpc::Status status = stub->StepSession(&context, request, &session);
  if (!status.ok()) return ErrorReply(FromGrpc(status));
  return SessionReply(session);
}

}  // namespace eddy::web
