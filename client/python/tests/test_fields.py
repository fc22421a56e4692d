"""Sampling, LIC and studies through the Python client, checked against
mathematics (finite differences, lattice zeros, closed-form orders)."""

import grpc
import numpy as np
import pytest

import eddy


def test_velocity_grid_is_indexed_by_axis_and_matches_point_samples(client):
    field = eddy.curl_noise(octaves=3, frequency=0.7, seed=11)
    grid = ((-1.0, 1.0, 5), (-0.5, 0.5, 4), (0.25, 0.75, 3))
    v = client.sample_velocity(field, grid=grid, jacobian=True)
    assert v.velocity.shape == (5, 4, 3, 3)
    assert v.jacobian.shape == (5, 4, 3, 3, 3)
    assert v.divergence.shape == (5, 4, 3)
    x, y, z = np.meshgrid(*v.coords, indexing="ij")
    points = np.stack([x.ravel(), y.ravel(), z.ravel()], axis=1)
    p = client.sample_velocity(field, points=points)
    np.testing.assert_allclose(p.velocity, v.velocity.reshape(-1, 3), rtol=0, atol=1e-12)


def test_curl_noise_is_divergence_free_and_its_jacobian_is_the_derivative(client):
    field = eddy.curl_noise(octaves=2, frequency=0.5, seed=5)
    grid = ((-1.3, 1.1, 4), (-0.9, 0.8, 3), (-0.4, 0.6, 2))
    v = client.sample_velocity(field, grid=grid, jacobian=True)
    scale = np.abs(v.jacobian).max()
    assert np.abs(v.divergence).max() < 1e-12 * max(scale, 1.0)
    # J[..., i, j] = dv_i/dx_j, by central differences (double precision:
    # error ~ h^2 |v'''| ~ 1e-8).
    h = 1e-4
    x, y, z = np.meshgrid(*v.coords, indexing="ij")
    base = np.stack([x.ravel(), y.ravel(), z.ravel()], axis=1)
    jac = v.jacobian.reshape(-1, 3, 3)
    for j in range(3):
        e = np.zeros(3)
        e[j] = h
        plus = client.sample_velocity(field, points=base + e).velocity
        minus = client.sample_velocity(field, points=base - e).velocity
        np.testing.assert_allclose((plus - minus) / (2 * h), jac[:, :, j], atol=1e-6 * scale,
                                   rtol=0)


def test_noise_vector_field_is_curl_noises_potential_with_a_nonzero_divergence(client):
    # The same parameters as curl noise; velocity = the potential's channels,
    # so its divergence (the Jacobian's trace) is of order |grad psi| ~ 0.5.
    field = eddy.noise_vector(octaves=2, frequency=0.5, seed=5, fade="cubic")
    grid = ((-1.3, 1.1, 4), (-0.9, 0.8, 3), (-0.4, 0.6, 2))
    v = client.sample_velocity(field, grid=grid, jacobian=True)
    trace = np.trace(v.jacobian, axis1=-2, axis2=-1)
    np.testing.assert_allclose(v.divergence, trace, rtol=0, atol=1e-14)
    assert np.sqrt(np.mean(v.divergence ** 2)) > 0.05
    curl = client.sample_velocity(eddy.curl_noise(octaves=2, frequency=0.5, seed=5, fade="cubic"),
                                  grid=grid, jacobian=True)
    assert np.abs(curl.divergence).max() < 1e-12 * max(np.abs(curl.jacobian).max(), 1.0)


def test_perlin_noise_vanishes_on_the_lattice(client):
    n = client.sample_noise(grid=((0, 3, 4), (0, 2, 3), (-1, 1, 3)), gradient=True)
    assert n.values.shape == (4, 3, 3) and n.gradients.shape == (4, 3, 3, 3)
    assert np.abs(n.values).max() < 1e-12
    # ...but not its gradient (one of Perlin's 12 gradient vectors there).
    assert np.all(np.linalg.norm(n.gradients, axis=-1) > 0.5)
    off = client.sample_noise(grid=((0.3, 2.3, 3), (0.6, 1.6, 2)), dimension=2)
    assert off.values.shape == (3, 2) and np.abs(off.values).max() > 0


def test_fbm_noise_takes_an_fbm_spec(client):
    spec = eddy.fbm(octaves=1, frequency=1.0, amplitude=1.0)
    one = client.sample_noise("fbm", points=[[0.3, 0.6, 0.2]], fbm=spec)
    perlin = client.sample_noise("perlin", points=[[0.3, 0.6, 0.2]])
    # One octave at frequency 1, amplitude 1, shift 0 for band 0: Perlin itself.
    np.testing.assert_allclose(one.values, perlin.values, rtol=0, atol=1e-15)


def test_lic_of_a_uniform_field_has_its_speed_everywhere(client):
    image = client.render_lic(eddy.uniform((0.3, 0.4), dimension=2), width=48, height=32)
    assert image.shape == (32, 48) and image.dtype == np.uint8
    full = client.render_lic(eddy.uniform((0.3, 0.4), dimension=2), width=48, height=32,
                             full=True)
    np.testing.assert_array_equal(full.gray, image)
    np.testing.assert_allclose(full.speed, 0.5, rtol=1e-6)
    assert full.max_speed == pytest.approx(0.5)


def test_bad_sampling_requests_are_refused(client):
    with pytest.raises(ValueError):
        client.sample_velocity(grid=((0, 1, 2),), points=[[0, 0, 0]])
    with pytest.raises(ValueError):
        client.sample_velocity(points=[[0, 0]])  # a 3D field needs 3 coordinates
    with pytest.raises(ValueError):
        client.sample_velocity(grid=((0, 1, 0), (0, 1, 2), (0, 1, 2)))
    with pytest.raises(eddy.Error) as e:
        client.sample_velocity(eddy.curl_noise(octaves=13), grid=((0, 1, 2),) * 3)
    assert "octaves" in e.value.message


def test_convergence_orders_on_the_circle(client):
    study = client.run_convergence("circle", integrators=["euler", "midpoint", "rk4"],
                                   steps=[64, 128, 256, 512])
    assert study.problem == "circle"
    assert len(study.rows) == 12
    assert {r["integrator"] for r in study.rows} == {"euler", "midpoint", "rk4"}
    assert study.observed_order("euler") == pytest.approx(1, abs=0.2)
    assert study.observed_order("midpoint") == pytest.approx(2, abs=0.2)
    assert study.observed_order("rk4") == pytest.approx(4, abs=0.2)
    # Forward Euler's one-step area factor on the circle is 1 + h^2 > 1.
    euler = [r for r in study.rows if r["integrator"] == "euler"]
    for r in euler:
        assert r["area_factor"] == pytest.approx(1 + r["h"] ** 2, rel=1e-9)
    try:
        import pandas  # noqa: F401
    except ImportError:
        return
    assert len(study.to_dataframe()) == 12


def test_implicit_midpoint_is_order_two_and_area_preserving(client):
    study = client.run_convergence("oscillator", integrators=["implicit_midpoint"],
                                   steps=[64, 128, 256, 512], laps=1.25)
    assert study.observed_order("implicit_midpoint") == pytest.approx(2, abs=0.1)
    # The Cayley transform of a skew matrix: a rotation, area factor 1.
    for r in study.rows:
        assert r["area_factor"] == pytest.approx(1, abs=1e-12)
        assert r["newton_failures"] == 0


def test_a_geometric_sweep_classifies_rows_and_brackets_the_orders(client):
    study = client.run_convergence("circle", integrators=["euler", "rk4"], laps=1.25,
                                   sweep=(16, 16384, 11))
    steps = [r["steps"] for r in study.rows if r["integrator"] == "rk4"]
    assert steps == [round(1.25 * 16 * 2 ** k) for k in range(11)]
    regimes = {i: [r["regime"] for r in study.rows if r["integrator"] == i]
               for i in ("euler", "rk4")}
    assert regimes["euler"][0] == "pre_asymptotic"
    assert regimes["rk4"][-1] == "roundoff"
    for s in study.summaries:
        assert s["order_ci_low"] - 0.2 <= s["nominal_order"] <= s["order_ci_high"] + 0.2, s
        assert s["order_r2"] > 0.99
        assert s["rows_used"] == regimes[s["integrator"]].count("asymptotic")
    self_study = client.run_convergence("circle", integrators=["euler", "rk4"], laps=1.25,
                                        sweep=(16, 4096, 9), reference="self")
    assert self_study.response.reference == eddy.studies_pb2.REFERENCE_SELF
    for s in self_study.summaries:  # the same orders without the exact solution
        assert s["order_ci_low"] - 0.2 <= s["nominal_order"] <= s["order_ci_high"] + 0.2, s
    with pytest.raises(eddy.Error) as e:
        client.run_convergence("circle", sweep=(1, 4, 10))
    assert e.value.code == grpc.StatusCode.INVALID_ARGUMENT
    assert "would repeat" in e.value.message


def test_a_study_of_any_field_and_of_a_live_sessions_field(client):
    # The 2D rotation from (1, 0): midpoint's N-step map has det
    # (1 + (wh)^4/4)^N, so its volume error is that minus 1.
    study = client.run_convergence("field", integrators=["midpoint", "rk4"],
                                   steps=[32, 64, 128], duration=2,
                                   field=eddy.rotation(1.5, dimension=2), field_start=(1, 0, 0))
    assert study.field.dimension == 2
    assert study.field_start == (1, 0, 0)
    assert study.observed_order("rk4") == pytest.approx(4, abs=0.1)
    for r in study.rows:
        if r["integrator"] == "midpoint":
            x = 1.5 * r["h"]
            assert r["volume_error"] == pytest.approx((1 + x ** 4 / 4) ** r["steps"] - 1,
                                                      rel=1e-6)
    # A paused session's field, at its time, from its domain box's centre.
    session = client.create_session(particles=64, run_state="paused",
                                    field=eddy.curl_noise(octaves=2, frequency=0.5,
                                                          time_scale=2, dimension=2),
                                    domain_box=((0, 0, 0), (2, 4, 0)))
    info = session.step(10)
    study = client.run_convergence("field", integrators=["rk4"], steps=[16, 32],
                                   session_id=session.id, reference="self")
    assert study.field == info.config.field
    assert study.field_start == (1, 2, 0)
    assert study.field_time == pytest.approx(info.time)
    assert session.info().state_hash == info.state_hash  # untouched
    with pytest.raises(eddy.Error) as e:
        client.run_convergence("field", session_id="s-000000000000")
    assert e.value.code == grpc.StatusCode.NOT_FOUND
