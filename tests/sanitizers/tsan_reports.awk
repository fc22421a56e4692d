# Sorts ThreadSanitizer reports into eddy's and gRPC's (scripts/test-tsan.sh).
#   awk -v root=REPO -v ours=FILE -v third=FILE -f tsan_reports.awk report...
# prints "EDDY THIRD_PARTY", the counts, and writes each report to one file.
#
# Why not a TSan suppression file: gRPC and protobuf are Debian's,
# uninstrumented, and gRPC's core hands work between its threads with atomics
# TSan cannot see, so code on both sides of such a hand-off "races". Those
# sides are mostly gRPC's header-only callback and interceptor classes,
# compiled into eddy's binaries, and the absl::Status / Cord payloads gRPC
# makes on one thread and reads on another. A suppression matches a name in
# any frame of a report, and every eddy reactor callback runs beneath those
# same gRPC frames, so "race:grpc::internal::..." would hide eddy's races too.
# This rule looks at who makes each access instead.
#
# The owner of an access: walk its stack from the top, skipping frames that
# act for their caller (the standard library, Abseil, the TSan runtime and
# the libc calls it intercepts) and gRPC's header-only code (/usr/include/
# grpcpp: eddy calls it as an API, e.g. StartWrite); the first other frame
# owns the access. It is eddy's when it is eddy's code (server/, client/,
# tests/, namespace eddy::, generated eddy::v1 too), else third-party (gRPC's
# libraries calling back, or anything else).
#
# A report is eddy's, and fails the gate, when eddy owns an access, except
# one case: eddy owns one access, gRPC the other (or TSan could not restore
# the other's stack), and the memory is a heap block gRPC allocated (its
# allocation stack's owner is not eddy's). That is
# gRPC handing one of its own objects (a call's interceptor batch, a message
# in the call arena) to eddy's callback, possibly on memory it recycled or
# built while polling on another thread (in a test, the client's thread runs
# server work). What this can miss: eddy touching a gRPC object after its
# call ended, at the same time as gRPC (ASan sees the use after free).
# Reports that are not data races (lock-order inversion, a mutex misused,
# a thread leaked) use every stack except the location and thread creation.
function flush() {
  if (blk == "") return
  if (eddy_accesses > 0 && !(race && eddy_accesses == 1 && grpc_block)) mine = 1
  if (mine) { m++; printf "%s", blk > ours } else { t++; printf "%s", blk > third }
  blk = ""
}
function acts_for_caller(line) {
  return $2 ~ /^(std::|__gnu_cxx::|absl::|operator (new|delete)|mem(cpy|move|set|cmp)$|str[a-z]*$|(free|malloc|realloc|calloc)$|__tsan|__interceptor)/ ||
         index(line, "/usr/include/c++/") || index(line, "(libtsan.so") ||
         index(line, "(libabsl_") || index(line, "/src/absl/") || index(line, "/usr/include/grpcpp/")
}
function eddys(line) {
  return $2 ~ /^eddy::/ || index(line, root "/server/") || index(line, root "/client/") ||
         index(line, root "/tests/") || line ~ / \.\.\/(server|client|tests)\//
}
/WARNING: ThreadSanitizer/ {
  flush(); mine = 0; race = /data race/; kind = ""
  eddy_accesses = 0; grpc_block = 0
}
# A stack's header. In a data race, "Read/Write/Atomic ..." and "Previous
# ..." are the accesses and "Location is heap block ..." the allocation.
/^  [A-Z]/ {
  if ($0 ~ /^  Location is heap block/) kind = "block"
  else if (race) kind = ($0 ~ /^  (Read|Write|Atomic|Previous)/) ? "access" : ""
  else kind = ($0 !~ /^  (Thread T|Location is)/) ? "access" : ""
  owned = 0
}
/^    #[0-9]+ / {
  if (kind != "" && !owned && !acts_for_caller($0)) {
    owned = 1
    if (kind == "access") { if (eddys($0)) eddy_accesses++ }
    else if (!eddys($0)) grpc_block = 1
  }
}
{ if (/WARNING: ThreadSanitizer/ || blk != "") blk = blk $0 "\n" }
END { flush(); printf "%d %d\n", m, t }
