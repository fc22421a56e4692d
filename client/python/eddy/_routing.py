"""Where calls go when eddyd runs as several replicas.

The same rules as the C++ clients (client/common/routing.h, where they are
explained): a session id "NAME/s-..." is owned by replica NAME, reachable as
NAME.HOST:PORT when the server address is a DNS name; stateless calls may
go to any replica and use "dns:///HOST:PORT" with round-robin balancing.
"""


def _split_host_port(server):
    if "://" in server or server.startswith("unix:"):
        return None
    colon = server.rfind(":")
    if colon <= 0 or colon + 1 == len(server):
        return None
    host, port = server[:colon], server[colon + 1:]
    if ":" in host and not host.startswith("["):
        return None  # a bare IPv6 address
    return host, port


def is_literal_host(host):
    """True for "localhost", IPv4 literals and IPv6 literals."""
    if host in ("", "localhost") or host.startswith("[") or ":" in host:
        return True
    return all(c.isdigit() or c == "." for c in host)


def session_target(server, session_id):
    """The address for calls about session `session_id`."""
    slash = session_id.find("/")
    if slash <= 0:
        return server
    split = _split_host_port(server)
    if split is None or is_literal_host(split[0]):
        return server
    host, port = split
    replica = session_id[:slash]
    if host.startswith(replica + "."):
        return server
    return "%s.%s:%s" % (replica, host, port)


def stateless_target(server):
    """The target for stateless calls (sampling, LIC, studies)."""
    split = _split_host_port(server)
    if split is None or is_literal_host(split[0]):
        return server
    return "dns:///" + server
