// The canonical name of a gRPC status code ("NOT_FOUND"), for messages.

#ifndef EDDY_CLIENT_COMMON_STATUS_NAME_H_
#define EDDY_CLIENT_COMMON_STATUS_NAME_H_

namespace eddy::client {

// "OK", "CANCELLED", ..., "UNAUTHENTICATED"; "UNKNOWN" outside 0..16.
const char* StatusCodeName(int code);

}  // namespace eddy::client

#endif  // EDDY_CLIENT_COMMON_STATUS_NAME_H_
