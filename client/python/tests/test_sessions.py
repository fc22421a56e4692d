"""Sessions and snapshots through the Python client, against a real eddyd."""

import threading

import grpc
import numpy as np
import pytest

import eddy
from conftest import wait_for

# Half a quantum of quantized16 positions in the default [-2, 2] box.
HALF_QUANTUM = 4.0 / 65535 / 2


def test_lifecycle_create_step_update_pause_resume_delete(client):
    field = eddy.curl_noise(octaves=2, frequency=0.5, seed=3,
                            obstacles=[eddy.sphere((0, 0, 0), 0.6)])
    s = client.create_session(particles=2000, field=field, integrator="rk4", dt=0.01,
                              run_state="paused")
    info = s.info()
    assert info.id == s.id
    assert info.config.particle_count == 2000
    assert info.config.integrator == eddy.types_pb2.INTEGRATOR_RK4
    assert info.run_state == eddy.sessions_pb2.RUN_STATE_PAUSED
    assert len(info.config.field.terms[0].curl.obstacles.shapes) == 1
    before = info.step
    assert s.step(5).step == before + 5
    assert s.update(dt=0.02).config.dt == pytest.approx(0.02)
    assert s.resume(target_rate=30).run_state == eddy.sessions_pb2.RUN_STATE_RUNNING
    assert s.info().target_rate == 30
    assert s.pause().run_state == eddy.sessions_pb2.RUN_STATE_PAUSED
    assert s.id in [x.id for x in client.list_sessions()]
    s.delete()
    with pytest.raises(eddy.Error) as e:
        s.info()
    assert e.value.code == grpc.StatusCode.NOT_FOUND
    assert s.id in e.value.message


def collect(session, n, **options):
    """{sequence: Snapshot} of the first n snapshots of a watch."""
    out = {}
    for snap in session.watch(**options):
        out[snap.sequence] = snap
        if len(out) == n:
            break
    return out


def test_float32_and_quantized16_carry_the_same_state(client):
    s = client.create_session(particles=3000, field=eddy.curl_noise(octaves=2),
                              run_state="running", target_rate=20)
    try:
        got = {}
        threads = [threading.Thread(target=lambda k=k, enc=enc: got.__setitem__(
            k, collect(s, 8, encoding=enc, velocities=True, speed=True)))
            for k, enc in (("f", "float32"), ("q", "quantized16"))]
        for t in threads:
            t.start()
        for t in threads:
            t.join(60)
        common = sorted(set(got["f"]) & set(got["q"]))
        assert common, "no snapshot seen by both viewers: %s %s" % (list(got["f"]), list(got["q"]))
        f, q = got["f"][common[0]], got["q"][common[0]]
        assert f.positions.dtype == np.float32 and f.positions.shape == (3000, 3)
        assert q.positions.dtype == np.float32 and q.positions.shape == (3000, 3)
        assert f.step == q.step and f.time == q.time
        assert f.encoding == "float32" and q.encoding == "quantized16"
        # Periodic domain: every particle inside the box.
        assert np.all(f.positions >= -2) and np.all(f.positions <= 2)
        # Quantisation to the box: within half a quantum (+ float32 rounding).
        np.testing.assert_allclose(q.positions, f.positions, atol=HALF_QUANTUM + 1e-6, rtol=0)
        # Speed is |velocity| (eddyd computes it in float32).
        np.testing.assert_allclose(f.speed, np.linalg.norm(f.velocities, axis=1), rtol=1e-5)
        vmax = np.abs(f.velocities).max()
        np.testing.assert_allclose(q.velocities, f.velocities, atol=vmax / 65535 + 1e-6, rtol=0)
        sequences = sorted(got["f"])
        assert sequences == sorted(set(sequences))
        assert all(snap.skipped >= 0 for snap in got["f"].values())
    finally:
        s.delete()


def density_cv(positions, lo, hi, cells):
    """The density CV of sessions.proto, computed independently: counts on
    `cells` per axis of the box [lo, hi] (max face in the last cell), stddev
    over all cells / mean."""
    x = positions.astype(np.float64)
    j = np.floor((x - lo) * (cells / (hi - lo))).astype(np.int64)
    j = np.minimum(j, cells - 1)
    counts = np.bincount(j[:, 0] + cells * (j[:, 1] + cells * j[:, 2]), minlength=cells ** 3)
    return counts.std() / counts.mean()


def test_snapshots_and_sessions_carry_the_density_cv(client):
    # At 1 step/s the first snapshots come before the tracers leave the
    # central eighth of the box they start in: CV ~ sqrt(8 (1 + 512/3000) - 1)
    # = 2.9, far above the Poisson level of a uniform start, sqrt(4096/3000).
    s = client.create_session(particles=3000, run_state="running", target_rate=1)
    poisson = (4096 / 3000) ** 0.5
    try:
        snap = next(iter(s.watch()))
        assert snap.density_cv > 2 * poisson
        assert snap.density_cv == pytest.approx(density_cv(snap.positions, -2.0, 2.0, 16),
                                                rel=1e-12)
        assert "density_cv=%.4g" % snap.density_cv in repr(snap)
        assert s.info().density_cv > 2 * poisson
    finally:
        s.delete()


def test_a_snapshot_over_4_mib_arrives_in_chunks_and_is_joined(client):
    # 400k float32 particles: 4.8 MB, over gRPC's default 4 MiB message
    # limit, so the watch (4 MiB cap) gets two chunks per snapshot; a second
    # watch allowed 64 MiB messages gets it whole. Both must agree.
    s = client.create_session(particles=400_000, field=eddy.uniform((0.1, 0, 0)),
                              integrator="euler", run_state="running", target_rate=5)
    try:
        got = {}
        threads = [
            threading.Thread(target=lambda: got.__setitem__("chunked", collect(s, 3))),
            threading.Thread(target=lambda: got.__setitem__(
                "whole", collect(s, 3, max_message_bytes=64 << 20)))]
        for t in threads:
            t.start()
        for t in threads:
            t.join(120)
        common = sorted(set(got["chunked"]) & set(got["whole"]))
        assert common
        a, b = got["chunked"][common[0]], got["whole"][common[0]]
        assert a.positions.shape == (400_000, 3) == b.positions.shape
        assert a.total_particles == 400_000
        np.testing.assert_array_equal(a.positions, b.positions)
    finally:
        s.delete()


def test_breaking_out_of_a_watch_closes_the_stream(client):
    s = client.create_session(particles=100, run_state="running", target_rate=50)
    try:
        for snap in s.watch(rate_hz=50, max_particles=10):
            assert len(snap) == 10 and snap.stride == 10
            break
        wait_for(lambda: s.info().viewers == 0, what="the viewer to leave")
    finally:
        s.delete()


def test_a_deleted_session_ends_its_watch(client):
    s = client.create_session(particles=100, run_state="running", target_rate=50)
    seen = []

    def watch():
        for snap in s.watch():
            seen.append(snap.sequence)

    t = threading.Thread(target=watch)
    t.start()
    wait_for(lambda: seen, what="a first snapshot")
    s.delete()
    t.join(30)
    assert not t.is_alive()


def test_bad_values_raise_errors_with_the_servers_message(client):
    with pytest.raises(eddy.Error) as e:
        client.create_session(particles=0)
    assert e.value.code == grpc.StatusCode.INVALID_ARGUMENT
    assert "particle_count" in e.value.message
    with pytest.raises(eddy.Error) as e:
        client.create_session(dt=-1)
    assert e.value.code == grpc.StatusCode.INVALID_ARGUMENT and "dt" in e.value.message
    with pytest.raises(ValueError, match="rk4"):
        client.create_session(integrator="rk5")
    with pytest.raises(eddy.Error) as e:
        client.session("s-000000000000").step(1)
    assert e.value.code == grpc.StatusCode.NOT_FOUND
    with pytest.raises(eddy.Error) as e:
        next(iter(client.session("s-000000000000").watch()))
    assert e.value.code == grpc.StatusCode.NOT_FOUND
    with pytest.raises(ValueError):
        eddy.curl_noise(dimension=2) + eddy.uniform((1, 0, 0))
