#include "server/service/auth.h"

#include <openssl/crypto.h>
#include <openssl/evp.h>

#include <utility>

#include "absl/status/status.h"
#include "absl/strings/ascii.h"
#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_split.h"
#include "absl/strings/strip.h"
#include "server/service/read_file.h"

namespace eddy::service {
namespace {

constexpr size_t kMinTokenBytes = 16;
constexpr size_t kMaxTokenBytes = 512;

absl::Status LineError(absl::string_view path, int line, absl::string_view what) {
  return absl::InvalidArgumentError(absl::StrCat(path, ":", line, ": ", what));
}

bool IsTokenChar(char c) { return c > ' ' && c < 0x7f && c != '#'; }

}  // namespace

const char* RoleName(Role role) {
  switch (role) {
    case Role::kViewer:
      return "viewer";
    case Role::kOperator:
      return "operator";
  }
  return "?";
}

int TokenTable::CountOf(Role role) const {
  int n = 0;
  for (const TokenEntry& e : entries) n += e.role == role ? 1 : 0;
  return n;
}

std::array<uint8_t, 32> TokenDigest(absl::string_view token) {
  std::array<uint8_t, 32> digest{};
  unsigned int size = 0;
  // EVP_Digest cannot fail for SHA-256 on memory short of an allocation
  // failure, after which the zero digest matches no table entry (every
  // entry was hashed the same way, and a failure there fails the load).
  EVP_Digest(token.data(), token.size(), digest.data(), &size, EVP_sha256(), nullptr);
  return digest;
}

absl::StatusOr<TokenTable> ParseTokenTable(absl::string_view text, absl::string_view path) {
  TokenTable table;
  int line_number = 0;
  for (absl::string_view line : absl::StrSplit(text, '\n')) {
    ++line_number;
    if (const size_t hash = line.find('#'); hash != absl::string_view::npos) {
      line = line.substr(0, hash);
    }
    std::vector<absl::string_view> fields =
        absl::StrSplit(line, absl::ByAnyChar(" \t\r\v\f"), absl::SkipEmpty());
    if (fields.empty()) continue;
    if (fields.size() == 1) {
      return LineError(path, line_number, "missing the ROLE after the token (TOKEN ROLE [NAME])");
    }
    if (fields.size() > 3) {
      return LineError(path, line_number,
                       absl::StrCat(fields.size(), " fields; want TOKEN ROLE [NAME]"));
    }
    const absl::string_view token = fields[0];
    if (token.size() < kMinTokenBytes || token.size() > kMaxTokenBytes) {
      return LineError(path, line_number,
                       absl::StrCat("the token has ", token.size(), " characters; want ",
                                    kMinTokenBytes, " to ", kMaxTokenBytes));
    }
    for (char c : token) {
      if (!IsTokenChar(c)) {
        return LineError(path, line_number,
                         "the token has a character that is not printable ASCII");
      }
    }
    TokenEntry entry;
    if (fields[1] == "viewer") {
      entry.role = Role::kViewer;
    } else if (fields[1] == "operator") {
      entry.role = Role::kOperator;
    } else {
      return LineError(
          path, line_number,
          absl::StrCat("unknown role '", fields[1].substr(0, 32), "' (want viewer or operator)"));
    }
    entry.name = fields.size() == 3 ? std::string(fields[2]) : absl::StrCat("line ", line_number);
    entry.digest = TokenDigest(token);
    for (const TokenEntry& earlier : table.entries) {
      if (earlier.digest == entry.digest) {
        return LineError(path, line_number,
                         absl::StrCat("duplicate token (the same as '", earlier.name, "')"));
      }
    }
    table.entries.push_back(std::move(entry));
  }
  if (table.entries.empty()) {
    return absl::InvalidArgumentError(
        absl::StrCat(path, ": no tokens (want lines of TOKEN ROLE [NAME])"));
  }
  return table;
}

absl::StatusOr<TokenTable> LoadTokenTable(const std::string& path) {
  absl::StatusOr<std::string> text = ReadSmallFile("auth tokens", path);
  if (!text.ok()) return text.status();
  return ParseTokenTable(*text, path);
}

void Authorizer::Replace(TokenTable table) {
  auto shared = std::make_shared<const TokenTable>(std::move(table));
  absl::MutexLock lock(&mu_);
  table_ = std::move(shared);
}

bool Authorizer::enabled() const { return table() != nullptr; }

std::shared_ptr<const TokenTable> Authorizer::table() const {
  absl::MutexLock lock(&mu_);
  return table_;
}

grpc::Status Authorizer::Check(const grpc::ServerContextBase& context, Role needed,
                               absl::string_view rpc) const {
  const std::shared_ptr<const TokenTable> table = this->table();
  if (table == nullptr) return grpc::Status::OK;
  const auto& metadata = context.client_metadata();
  const auto header = metadata.find("authorization");
  if (header == metadata.end()) {
    return grpc::Status(grpc::StatusCode::UNAUTHENTICATED,
                        absl::StrCat(rpc,
                                     " needs a token: send 'authorization: Bearer TOKEN' "
                                     "(eddy --token-file FILE or $EDDY_TOKEN)"));
  }
  absl::string_view value(header->second.data(), header->second.size());
  if (value.size() < 7 || !absl::EqualsIgnoreCase(value.substr(0, 7), "bearer ")) {
    return grpc::Status(grpc::StatusCode::UNAUTHENTICATED,
                        "the authorization metadata is not 'Bearer TOKEN'");
  }
  value = absl::StripLeadingAsciiWhitespace(value.substr(7));
  const std::array<uint8_t, 32> digest = TokenDigest(value);
  // Every entry is compared, in constant time, whatever matched before.
  const TokenEntry* match = nullptr;
  for (const TokenEntry& entry : table->entries) {
    const bool equal = CRYPTO_memcmp(entry.digest.data(), digest.data(), digest.size()) == 0;
    match = equal ? &entry : match;
  }
  if (match == nullptr) {
    return grpc::Status(grpc::StatusCode::UNAUTHENTICATED, "unknown token");
  }
  if (match->role == Role::kViewer && needed == Role::kOperator) {
    return grpc::Status(grpc::StatusCode::PERMISSION_DENIED,
                        absl::StrCat(rpc, " needs the operator role; token '", match->name,
                                     "' has the viewer role"));
  }
  return grpc::Status::OK;
}

}  // namespace eddy::service
