// The little JSON eddy-web writes by hand: strings and error bodies.
// Sessions are printed by protobuf's JSON printer (http_api.cc).

#ifndef EDDY_CLIENT_WEB_JSON_H_
#define EDDY_CLIENT_WEB_JSON_H_

#include <string>

#include "absl/status/status.h"
#include "absl/strings/string_view.h"

namespace eddy::web {

// `text` as a JSON string literal, quotes included: `"`, `\` and control
// characters escaped (\n, \t, ..., \u00XX), and `<` as \u003c so that the
// text can never close a <script> element. UTF-8 passes through unchanged.
std::string JsonString(absl::string_view text);

// {"error": "MESSAGE", "code": "NOT_FOUND"} for a non-OK status.
std::string ErrorJson(const absl::Status& status);

}  // namespace eddy::web

#endif  // EDDY_CLIENT_WEB_JSON_H_
