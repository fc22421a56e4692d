// The page's files (client/web/assets/), compiled into eddy-web by
// cmake/EmbedAssets.cmake so that the binary serves them with no files
// beside it and the page needs no network beyond the gateway.

#ifndef EDDY_CLIENT_WEB_EMBEDDED_ASSETS_H_
#define EDDY_CLIENT_WEB_EMBEDDED_ASSETS_H_

#include <cstddef>

#include "absl/strings/string_view.h"

namespace eddy::web {

struct EmbeddedAsset {
  const char* name;  // file name in assets/, e.g. "viewer.js"
  const unsigned char* data;
  size_t size;
};

// The asset called `name`, or null.
const EmbeddedAsset* FindAsset(absl::string_view name);

}  // namespace eddy::web

#endif  // EDDY_CLIENT_WEB_EMBEDDED_ASSETS_H_
