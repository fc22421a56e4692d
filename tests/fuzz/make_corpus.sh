#!/bin/bash
# Regenerates the seed corpora tests/fuzz/corpus/<target>/ from the
# reviewable sources: seeds/<target>/*.txtpb (protobuf text format, encoded
# with protoc as the target's request type) and, for the targets whose input
# is not one message, files written below. Inputs the fuzzers found (crash
# regressions, named crash-*) live in the corpora directly and are kept, as
# do the checkpoint seeds (corpus/checkpoint/seed-*: a mode byte, then a
# checkpoint file eddyd wrote: 5 3D float tracers, and 3 2D double inertial
# particles with a lifetime, each after a few steps).
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
root=$(cd "$here/../.." && pwd)
declare -A type=(
  [create_session]=CreateSessionRequest [update_session]=UpdateSessionRequest
  [sample_noise]=SampleNoiseRequest [sample_velocity]=SampleVelocityRequest
  [render_lic]=RenderLicRequest [run_convergence]=RunConvergenceRequest
  [snapshot_decode]=Snapshot)
for target in "${!type[@]}"; do
  mkdir -p "$here/corpus/$target"
  for seed in "$here/seeds/$target"/*.txtpb; do
    out="$here/corpus/$target/$(basename "$seed" .txtpb).pb"
    protoc -I "$root/proto" --encode="eddy.v1.${type[$target]}" "$root"/proto/eddy/v1/*.proto \
      < "$seed" > "$out"
  done
done

# recording: a format byte (0 .ndjson, 1 .csv, 2 .bin), then the file.
mkdir -p "$here/corpus/recording" "$here/corpus/watch_session"
rm -f "$here/corpus/watch_session"/random-*
python3 - "$here/corpus" <<'PY'
import base64, json, random, struct, sys
corpus = sys.argv[1]
pos = struct.pack("<6f", 1, 2, 3, -1, -2, -3)
snap = {"sequence": "1", "step": "5", "time": 0.05, "dimension": 3, "totalParticles": "2",
        "particleCount": 2, "stride": "1", "encoding": "ENCODING_FLOAT32",
        "bounds": {"min": {"x": -2, "y": -2, "z": -2}, "max": {"x": 2, "y": 2, "z": 2}},
        "positions": base64.b64encode(pos).decode()}
open(f"{corpus}/recording/ndjson", "wb").write(b"\0" + (json.dumps(snap) + "\n").encode() * 2)
csv = "sequence,step,time,particle,x,y,z\n1,5,0.05,0,1,2,3\n1,5,0.05,1,-1,-2,-3\n2,6,0.06,0,1,2,3\n"
open(f"{corpus}/recording/csv", "wb").write(b"\1" + csv.encode())
def record(seq, quantized, flags, n):
    element = 2 if quantized else 4
    body = struct.pack("<QqdQQQIIII", seq, seq * 2, seq * 0.01, 0, n, 1, 3, n,
                       2 if quantized else 1, flags)
    body += struct.pack("<6d", -2, -2, -2, 2, 2, 2) + struct.pack("<2d", 1.5, 2.5)
    triples = bytes(random.Random(seq).getrandbits(8) for _ in range(n * 3 * element))
    body += triples + (triples if flags & 1 else b"") + (b"\7" * n * element if flags & 2 else b"")
    return struct.pack("<I", len(body)) + body
header = b"EDDYREC1" + struct.pack("<II", 1, 0)
open(f"{corpus}/recording/bin", "wb").write(
    b"\2" + header + record(1, False, 0, 2) + record(2, True, 3, 3))
PY

# watch_session: FuzzedDataProvider bytes. They start with the request as
# ConsumeRandomLengthString reads it (backslashes doubled, then a backslash
# and another byte end it); the rest (frame, bounds, floats) any bytes.
for seed in "$here/seeds/watch_session"/*.txtpb "empty"; do
  name=$(basename "$seed" .txtpb)
  for i in 0 1; do
    {
      if [ "$seed" != empty ]; then
        protoc -I "$root/proto" --encode=eddy.v1.WatchSessionRequest \
          "$root"/proto/eddy/v1/*.proto < "$seed" | sed 's/\\/\\\\/g'
      fi
      printf '\\\001'
      head -c $((300 + 900 * i)) /dev/zero | tr '\0' '\103'
    } > "$here/corpus/watch_session/$name-$i"
  done
done
echo "corpora written under $here/corpus"
