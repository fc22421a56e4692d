"""eddyd --metrics_listen: the /metrics page, parsed with Prometheus' own
Python parser (prometheus_client), moves with the calls made; the Grafana
dashboard and the Kubernetes manifests ask only for what eddyd exports."""

import json
import os
import re
import subprocess
import tempfile
import urllib.request

import grpc
import pytest
import yaml
from prometheus_client.parser import text_string_to_metric_families

import eddy
from conftest import Eddyd, wait_for

REPO = os.path.dirname(os.path.dirname(os.path.dirname(os.path.dirname(
    os.path.abspath(__file__)))))


@pytest.fixture(scope="module")
def state_dir():
    with tempfile.TemporaryDirectory(prefix="eddy-metrics-") as d:
        yield d


@pytest.fixture(scope="module")
def server(eddyd_binary, state_dir):
    s = Eddyd(eddyd_binary, "--metrics_listen=127.0.0.1:0", "--state_dir=" + state_dir,
              "--checkpoint_interval=0.05", "--max_viewers=2")
    assert s.metrics_url is not None, "".join(s.log)
    yield s
    s.stop()


def scrape(server):
    """{(sample name, frozenset of labels): value} and the families by name."""
    with urllib.request.urlopen(server.metrics_url, timeout=10) as r:
        assert r.status == 200
        assert r.headers["Content-Type"].startswith("text/plain")
        text = r.read().decode()
    samples, families = {}, {}
    for family in text_string_to_metric_families(text):
        families[family.name] = family
        for s in family.samples:
            samples[(s.name, frozenset(s.labels.items()))] = s.value
    return samples, families


def value(samples, name, **labels):
    return samples.get((name, frozenset(labels.items())), 0.0)


def rpc(method, code="OK", service=None):
    if service is None:
        service = {"SampleVelocity": "eddy.v1.Fields", "SampleNoise": "eddy.v1.Fields",
                   "RenderLic": "eddy.v1.Fields",
                   "RunConvergence": "eddy.v1.Studies"}.get(method, "eddy.v1.Sessions")
    return dict(service=service, method=method, code=code)


def test_names_types_and_build_info_follow_prometheus_conventions(server):
    samples, families = scrape(server)
    eddy_families = [f for f in families.values() if f.name.startswith("eddy_")]
    # What an operator needs (the README's Metrics section lists each).
    required = {"eddy_rpc_handled", "eddy_rpc_duration_seconds", "eddy_rpc_in_flight",
                "eddy_sessions", "eddy_particles", "eddy_particle_steps", "eddy_steps",
                "eddy_steps_behind_target", "eddy_sessions_behind_target",
                "eddy_snapshots_published", "eddy_snapshots_sent", "eddy_snapshots_skipped",
                "eddy_viewers", "eddy_stream_sent_bytes", "eddy_worker_busy_seconds",
                "eddy_workers", "eddy_checkpoint_age_seconds", "eddy_checkpoint_failures",
                "eddy_checkpoints_written", "eddy_build_info", "process_cpu_seconds",
                "process_resident_memory_bytes"}
    assert required <= set(families), required - set(families)
    for f in eddy_families:
        assert re.fullmatch(r"eddy_[a-z][a-z0-9_]*", f.name), f.name
        assert f.documentation, f.name + " has no HELP"
        assert f.type in ("counter", "gauge", "histogram"), (f.name, f.type)
        if f.type == "counter":  # the parser strips _total from the family
            assert all(s.name == f.name + "_total" for s in f.samples), f.name
        # Base units: seconds and bytes, never ms or MB.
        assert not re.search(r"_(ms|milliseconds|mb|kb|minutes)(_|$)", f.name), f.name
        # Bounded cardinality: no session ids among the labels.
        for s in f.samples:
            assert "session" not in s.labels and "id" not in s.labels, s
    build = families["eddy_build_info"].samples
    assert len(build) == 1 and build[0].value == 1
    assert re.fullmatch(r"\d+\.\d+\.\d+", build[0].labels["version"])
    assert build[0].labels["simd_target"] in ("avx512vbmi", "avx512", "avx2", "sse4", "scalar")
    assert build[0].labels["grpc_version"].startswith("1.")
    assert families["eddy_rpc_duration_seconds"].type == "histogram"
    assert value(samples, "eddy_workers") >= 1
    assert value(samples, "process_resident_memory_bytes") > 1e6
    assert value(samples, "eddy_limit", limit="max_viewers") == 2


def test_rpc_counters_and_latency_move_with_the_calls(server, client):
    before, _ = scrape(server)
    for _ in range(3):
        client.list_sessions()
    with pytest.raises(eddy.Error) as e:
        client.session("s-000000000000").info()
    assert e.value.code == grpc.StatusCode.NOT_FOUND
    with pytest.raises(eddy.Error):
        client.create_session(particles=-5)
    after, _ = scrape(server)
    assert value(after, "eddy_rpc_handled_total", **rpc("ListSessions")) - \
        value(before, "eddy_rpc_handled_total", **rpc("ListSessions")) == 3
    assert value(after, "eddy_rpc_handled_total", **rpc("GetSession", "NOT_FOUND")) - \
        value(before, "eddy_rpc_handled_total", **rpc("GetSession", "NOT_FOUND")) == 1
    assert value(after, "eddy_rpc_handled_total", **rpc("CreateSession", "INVALID_ARGUMENT")) - \
        value(before, "eddy_rpc_handled_total", **rpc("CreateSession", "INVALID_ARGUMENT")) == 1
    labels = dict(service="eddy.v1.Sessions", method="ListSessions")
    count = value(after, "eddy_rpc_duration_seconds_count", **labels) - \
        value(before, "eddy_rpc_duration_seconds_count", **labels)
    assert count == 3
    total = value(after, "eddy_rpc_duration_seconds_sum", **labels) - \
        value(before, "eddy_rpc_duration_seconds_sum", **labels)
    assert 0 < total < 30
    # The +Inf bucket counts every call.
    assert value(after, "eddy_rpc_duration_seconds_bucket", le="+Inf", **labels) == \
        value(after, "eddy_rpc_duration_seconds_count", **labels)


def test_a_method_eddyd_does_not_serve_is_counted_without_its_name(server):
    channel = grpc.insecure_channel(server.address)
    made_up = "/eddy.v1.Sessions/NoSuchMethod%d" % os.getpid()
    before, _ = scrape(server)
    with pytest.raises(grpc.RpcError) as e:
        channel.unary_unary(made_up)(b"", timeout=10)
    assert e.value.code() == grpc.StatusCode.UNIMPLEMENTED
    channel.close()
    after, families = scrape(server)
    unknown = dict(service="unknown", method="unknown", code="UNIMPLEMENTED")
    assert value(after, "eddy_rpc_handled_total", **unknown) - \
        value(before, "eddy_rpc_handled_total", **unknown) == 1
    methods = {s.labels["method"] for s in families["eddy_rpc_handled"].samples}
    assert not any("NoSuchMethod" in m for m in methods)


def test_sessions_particles_and_steps_follow_the_sessions(server, client):
    before, _ = scrape(server)
    s = client.create_session(particles=1500, run_state="paused")
    mid, _ = scrape(server)
    assert value(mid, "eddy_sessions", state="paused") - \
        value(before, "eddy_sessions", state="paused") == 1
    assert value(mid, "eddy_particles") - value(before, "eddy_particles") == 1500
    s.step(20)
    stepped, _ = scrape(server)
    # Only this session steps (the module's other sessions are deleted).
    assert value(stepped, "eddy_steps_total") - value(mid, "eddy_steps_total") == 20
    assert value(stepped, "eddy_particle_steps_total") - \
        value(mid, "eddy_particle_steps_total") == 20 * 1500
    assert value(stepped, "eddy_worker_busy_seconds_total") > \
        value(mid, "eddy_worker_busy_seconds_total")
    # Durable (--state_dir): created and paused sessions get checkpoints.
    assert value(stepped, "eddy_durable_sessions") >= 1
    wait_for(lambda: value(scrape(server)[0], "eddy_checkpoints_written_total") >
             value(before, "eddy_checkpoints_written_total"), what="a checkpoint")
    wait_for(lambda: value(scrape(server)[0], "eddy_checkpoint_age_seconds") == 0,
             what="every change checkpointed")
    written, _ = scrape(server)
    assert value(written, "eddy_checkpoint_written_bytes_total") > \
        value(before, "eddy_checkpoint_written_bytes_total")
    assert value(written, "eddy_checkpoint_failures_total") == 0
    s.delete()
    after, _ = scrape(server)
    assert value(after, "eddy_sessions", state="paused") == value(before, "eddy_sessions",
                                                                  state="paused")
    assert value(after, "eddy_particles") == value(before, "eddy_particles")
    # Counters never go back when their session goes.
    assert value(after, "eddy_steps_total") == value(stepped, "eddy_steps_total")


def test_stream_counters_and_viewers(server, client):
    s = client.create_session(particles=800, run_state="running", target_rate=60)
    try:
        before, _ = scrape(server)
        got = 0
        for snap in s.watch(rate_hz=30):
            got += 1
            if got == 1:
                during, _ = scrape(server)
                assert value(during, "eddy_viewers") - value(before, "eddy_viewers") == 1
                assert value(during, "eddy_rpc_in_flight", service="eddy.v1.Sessions",
                             method="WatchSession") >= 1
            if got == 5:
                break

        def settled():
            now, _ = scrape(server)
            return value(now, "eddy_rpc_in_flight", service="eddy.v1.Sessions",
                         method="WatchSession") == 0 and now
        after = wait_for(settled, what="the stream to end")
        assert value(after, "eddy_streams_opened_total") - \
            value(before, "eddy_streams_opened_total") == 1
        assert value(after, "eddy_snapshots_sent_total") - \
            value(before, "eddy_snapshots_sent_total") >= 5
        assert value(after, "eddy_snapshots_published_total") - \
            value(before, "eddy_snapshots_published_total") >= 5
        messages = value(after, "eddy_stream_messages_sent_total") - \
            value(before, "eddy_stream_messages_sent_total")
        sent = value(after, "eddy_stream_sent_bytes_total") - \
            value(before, "eddy_stream_sent_bytes_total")
        assert messages >= 5
        # Each message carries 800 float32 positions at least.
        assert sent >= messages * 800 * 3 * 4
        # The client broke off the stream: CANCELLED, and its time counted.
        assert value(after, "eddy_rpc_handled_total", **rpc("WatchSession", "CANCELLED")) - \
            value(before, "eddy_rpc_handled_total", **rpc("WatchSession", "CANCELLED")) == 1
        # --max_viewers=2: a third stream is refused and counted.
        first, second = s.watch(), s.watch()
        next(first)
        next(second)
        with pytest.raises(eddy.Error) as e:
            next(s.watch())
        assert e.value.code == grpc.StatusCode.RESOURCE_EXHAUSTED
        first.close()
        second.close()
        refused, _ = scrape(server)
        assert value(refused, "eddy_streams_refused_total") - \
            value(before, "eddy_streams_refused_total") == 1
    finally:
        s.delete()


def test_a_session_that_cannot_keep_its_pace_shows_as_behind(server, client):
    # 20,000 particles at 100,000 steps/s: no machine keeps that pace.
    s = client.create_session(particles=20000, run_state="running", target_rate=100000)
    try:
        def behind():
            now, _ = scrape(server)
            return value(now, "eddy_sessions_behind_target") >= 1 and now
        now = wait_for(behind, what="the session to fall behind")
        assert value(now, "eddy_steps_behind_target") > 1
        s.pause()
        now, _ = scrape(server)
        assert value(now, "eddy_sessions_behind_target") == 0  # paused: no pace to keep
    finally:
        s.delete()


def test_bad_metrics_addresses_fail_clearly(eddyd_binary, server):
    for flag, message in [("--metrics_listen=nonsense", "is not HOST:PORT"),
                          ("--metrics_listen=127.0.0.1:99999", "is not HOST:PORT"),
                          # The running server's metrics port is taken.
                          ("--metrics_listen=127.0.0.1:%s" % server.metrics_url.split(":")[2]
                           .split("/")[0], "cannot serve metrics on")]:
        r = subprocess.run([eddyd_binary, "--listen=127.0.0.1:0", flag], capture_output=True,
                           text=True, timeout=30)
        assert r.returncode != 0, flag
        assert message in r.stderr, (flag, r.stderr)


def expressions(dashboard):
    for panel in dashboard["panels"]:
        for target in panel.get("targets", []):
            yield panel["title"], target["expr"]


def test_the_grafana_dashboard_queries_only_exported_metrics(server):
    with open(os.path.join(REPO, "deploy", "grafana", "eddy-dashboard.json")) as f:
        dashboard = json.load(f)
    _, families = scrape(server)
    names = set()
    for family in families.values():
        for s in family.samples:
            names.add(s.name)
    exprs = list(expressions(dashboard))
    assert len(exprs) >= 8
    for title, expr in exprs:
        used = set(re.findall(r"\b((?:eddy|process)_[a-z0-9_]+)", expr))
        assert used, (title, expr)
        assert used <= names, (title, used - names)


def test_the_kubernetes_pods_expose_metrics_to_scrapers():
    with open(os.path.join(REPO, "deploy", "k8s", "statefulset.yaml")) as f:
        docs = [d for d in yaml.safe_load_all(f) if d]
    sts = next(d for d in docs if d["kind"] == "StatefulSet")
    pod = sts["spec"]["template"]
    annotations = pod["metadata"]["annotations"]
    assert annotations["prometheus.io/scrape"] == "true"
    assert annotations["prometheus.io/path"] == "/metrics"
    container = next(c for c in pod["spec"]["containers"] if c["name"] == "eddyd")
    ports = {p["name"]: p["containerPort"] for p in container["ports"]}
    assert int(annotations["prometheus.io/port"]) == ports["metrics"]
    args = container.get("args", []) + container.get("command", [])
    assert "--metrics_listen=0.0.0.0:%d" % ports["metrics"] in args


def free_port():
    import socket
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def prometheus_query(base, expr):
    import urllib.parse
    url = base + "/api/v1/query?" + urllib.parse.urlencode({"query": expr})
    try:
        with urllib.request.urlopen(url, timeout=10) as r:
            return json.load(r)
    except urllib.error.HTTPError as e:  # a bad query is 400 with a JSON error
        body = e.read().decode(errors="replace")
        try:
            return json.loads(body)
        except ValueError:  # e.g. 503 while Prometheus starts
            return {"status": "error", "error": "HTTP %d: %s" % (e.code, body[:200])}


def test_a_real_prometheus_scrapes_eddyd_and_evaluates_every_dashboard_query(server, client):
    """Debian's Prometheus server (package prometheus) scrapes eddyd each
    second; every query of the dashboard must evaluate, and those about
    traffic this test makes must return series."""
    binary = "/usr/bin/prometheus"
    assert os.access(binary, os.X_OK), "Debian's prometheus package is not installed"
    s = client.create_session(particles=600, run_state="running", target_rate=60)
    port = free_port()
    with tempfile.TemporaryDirectory(prefix="eddy-prometheus-") as d:
        config = os.path.join(d, "prometheus.yml")
        target = server.metrics_url.split("/")[2]
        with open(config, "w") as f:
            yaml.safe_dump({"global": {"scrape_interval": "1s", "evaluation_interval": "1s"},
                            "scrape_configs": [{"job_name": "eddyd",
                                                "static_configs": [{"targets": [target]}]}]}, f)
        prom = subprocess.Popen([binary, "--config.file=" + config,
                                 "--storage.tsdb.path=" + os.path.join(d, "data"),
                                 "--web.listen-address=127.0.0.1:%d" % port],
                                stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
        base = "http://127.0.0.1:%d" % port
        try:
            def scraped_enough():
                try:
                    r = prometheus_query(base, 'count_over_time(up{job="eddyd"}[1m])')
                except OSError:
                    return False  # not listening yet
                res = r.get("data", {}).get("result", [])
                return bool(res) and float(res[0]["value"][1]) >= 5 and r
            # Traffic for the panels while Prometheus gathers samples.
            watch = s.watch(rate_hz=20)
            next(watch)
            for _ in range(3):
                client.list_sessions()
            wait_for(scraped_enough, timeout=60, what="Prometheus to scrape eddyd 5 times")
            up = prometheus_query(base, 'up{job="eddyd"}')["data"]["result"]
            assert up and up[0]["value"][1] == "1"
            with open(os.path.join(REPO, "deploy", "grafana", "eddy-dashboard.json")) as f:
                dashboard = json.load(f)
            empty = []
            for title, expr in expressions(dashboard):
                q = expr.replace("$instance", ".*").replace("$__rate_interval", "10s")
                r = prometheus_query(base, q)
                assert r["status"] == "success", (title, q, r.get("error"))
                if not r["data"]["result"]:
                    empty.append(title)
            watch.close()
            # What this module's traffic must show (error ratios and p99s of
            # idle methods may be empty).
            for title in ["RPC rate by method and code", "RPCs in flight", "Sessions by run state",
                          "Particles hosted", "Particle-steps per second", "Worker utilisation",
                          "Snapshots per second", "Viewers and stream bandwidth",
                          "Stream bytes per second", "CPU and memory", "Replicas"]:
                assert title not in empty, (title, empty)
        finally:
            prom.terminate()
            try:
                prom.wait(timeout=20)
            except subprocess.TimeoutExpired:
                prom.kill()
                prom.wait()
            s.delete()
