#include "client/web/json.h"

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "client/common/status_name.h"

namespace eddy::web {

std::string JsonString(absl::string_view text) {
  std::string out = "\"";
  out.reserve(text.size() + 2);
  for (const char c : text) {
    switch (c) {
      case '"':
        out += "\\\"";
        break;
      case '\\':
        out += "\\\\";
        break;
      case '\n':
        out += "\\n";
        break;
      case '\r':
        out += "\\r";
        break;
      case '\t':
        out += "\\t";
        break;
      case '<':
        out += "\\u003c";
        break;
      default:
        if (static_cast<unsigned char>(c) < 0x20) {
          out += absl::StrFormat("\\u%04x", static_cast<unsigned char>(c));
        } else {
          out += c;
        }
    }
  }
  out += '"';
  return out;
}

std::string ErrorJson(const absl::Status& status) {
  return absl::StrCat("{\"error\":", JsonString(status.message()), ",\"code\":",
                      JsonString(client::StatusCodeName(static_cast<int>(status.code()))), "}");
}

}  // namespace eddy::web
