#include "client/common/routing.h"

#include <cctype>

namespace eddy::client {
namespace {

// Splits "HOST:PORT" (HOST may be "[v6]"); false if there is no port or the
// address already carries a scheme ("dns:///...", "unix:...").
bool SplitHostPort(const std::string& server, std::string* host, std::string* port) {
  if (server.find("://") != std::string::npos || server.rfind("unix:", 0) == 0) return false;
  const size_t colon = server.rfind(':');
  if (colon == std::string::npos || colon == 0 || colon + 1 == server.size()) return false;
  *host = server.substr(0, colon);
  *port = server.substr(colon + 1);
  if (host->find(':') != std::string::npos && host->front() != '[') return false;  // bare v6
  return true;
}

}  // namespace

bool IsLiteralHost(const std::string& host) {
  if (host == "localhost" || host.empty()) return true;
  if (host.front() == '[' || host.find(':') != std::string::npos) return true;  // IPv6
  for (char c : host) {
    if (!(std::isdigit(static_cast<unsigned char>(c)) || c == '.')) return false;
  }
  return true;  // dotted digits: IPv4
}

std::string SessionTarget(const std::string& server, const std::string& id) {
  const size_t slash = id.find('/');
  if (slash == std::string::npos || slash == 0) return server;
  std::string host, port;
  if (!SplitHostPort(server, &host, &port) || IsLiteralHost(host)) return server;
  const std::string replica = id.substr(0, slash);
  // Already addressed to that replica (e.g. --server eddyd-1.eddyd:50051).
  if (host.rfind(replica + ".", 0) == 0) return server;
  return replica + "." + host + ":" + port;
}

std::string StatelessTarget(const std::string& server) {
  std::string host, port;
  if (!SplitHostPort(server, &host, &port) || IsLiteralHost(host)) return server;
  return "dns:///" + server;
}

}  // namespace eddy::client
