"""The one exception eddy raises for a failed call."""

import grpc


class Error(Exception):
    """A call eddyd (or the transport) refused.

    Attributes:
        code: the gRPC status code (``grpc.StatusCode``), e.g.
            ``grpc.StatusCode.INVALID_ARGUMENT`` for a bad value,
            ``NOT_FOUND`` for an unknown session.
        message: the server's message, which names the field, the value and
            the allowed range for a bad value.
        method: the RPC that failed, e.g. ``"CreateSession"``.
    """

    def __init__(self, code, message, method=""):
        self.code = code
        self.message = message
        self.method = method
        name = code.name if isinstance(code, grpc.StatusCode) else str(code)
        super().__init__("%s%s: %s" % (method + " " if method else "", name, message))

    @classmethod
    def from_rpc_error(cls, error, method=""):
        """An Error from a ``grpc.RpcError`` raised by a stub."""
        return cls(error.code(), error.details() or "", method)
