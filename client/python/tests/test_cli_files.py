"""The files `eddy watch --out` and `eddy sample velocity --out` write, read
back with the real readers — VTK's XML and PLY readers, NumPy's np.load —
and compared with the same stream as `eddy --json watch` prints it (the
snapshots it records) or with Client.sample_velocity. VTK is required:
without python3-vtk9 this module fails to import, it is not skipped."""

import base64
import json
import os
import signal
import subprocess
import xml.etree.ElementTree as ET

import numpy as np
import pytest
import vtk
from vtk.util.numpy_support import vtk_to_numpy

from conftest import wait_for


@pytest.fixture(scope="module")
def session(client_module):
    s = client_module.create_session(particles=700, target_rate=200)
    yield s
    s.delete()


@pytest.fixture(scope="module")
def client_module(server):
    import eddy
    with eddy.Client(server.address) as c:
        yield c


def run_eddy(eddy_binary, server, *args, check=True):
    p = subprocess.run([eddy_binary, "--server", server.address] + list(args),
                       capture_output=True, text=True, timeout=60)
    if check:
        assert p.returncode == 0, p.stderr
    return p


def floats(snapshot, field, width):
    raw = base64.b64decode(snapshot.get(field, ""))
    return np.frombuffer(raw, dtype="<f4").reshape((-1, width) if width > 1 else (-1,))


def watch_json(eddy_binary, server, session, out, *flags):
    """Runs `eddy --json watch` recording to `out`; the snapshots it printed."""
    p = run_eddy(eddy_binary, server, "--json", "watch", session.id, "--rate", "100",
                 "--out", str(out), *flags)
    return [json.loads(line) for line in p.stdout.splitlines()]


def read_vtp(path):
    r = vtk.vtkXMLPolyDataReader()
    r.SetFileName(str(path))
    r.Update()
    assert r.GetErrorCode() == 0, path
    return r.GetOutput()


def test_watch_pvd_is_a_collection_of_vtp_files_vtk_reads_as_streamed(
        eddy_binary, server, session, tmp_path):
    snaps = watch_json(eddy_binary, server, session, tmp_path / "run.pvd", "--frames", "4",
                       "--velocities", "--speed")
    assert len(snaps) == 4
    root = ET.parse(tmp_path / "run.pvd").getroot()
    assert root.tag == "VTKFile" and root.get("type") == "Collection"
    datasets = root.find("Collection").findall("DataSet")
    assert [d.get("file") for d in datasets] == ["run/run_%06d.vtp" % i for i in range(4)]
    for d, s in zip(datasets, snaps):
        assert float(d.get("timestep")) == s["time"]
        out = read_vtp(tmp_path / d.get("file"))
        n = s["particleCount"]
        assert out.GetNumberOfPoints() == n
        assert out.GetNumberOfVerts() == n  # drawn as points in ParaView
        assert np.array_equal(vtk_to_numpy(out.GetPoints().GetData()), floats(s, "positions", 3))
        pd = out.GetPointData()
        assert np.array_equal(vtk_to_numpy(pd.GetArray("velocity")), floats(s, "velocities", 3))
        assert np.array_equal(vtk_to_numpy(pd.GetArray("speed")), floats(s, "speed", 1))
        assert np.array_equal(vtk_to_numpy(pd.GetArray("particle")), np.arange(n))
        fd = out.GetFieldData()
        assert fd.GetArray("step").GetValue(0) == int(s["step"])
        assert fd.GetArray("sequence").GetValue(0) == int(s["sequence"])
        assert fd.GetArray("time").GetValue(0) == s["time"]
        assert fd.GetArray("TimeValue").GetValue(0) == s["time"]


def test_watch_pvd_stays_valid_while_running_and_after_ctrl_c(eddy_binary, server, session,
                                                              tmp_path):
    pvd = tmp_path / "live.pvd"
    p = subprocess.Popen([eddy_binary, "--server", server.address, "watch", session.id,
                          "--rate", "20", "--out", str(pvd)],
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        def datasets():
            if not pvd.exists():
                return 0
            # Every read sees a whole file: it is renamed into place.
            files = ET.parse(pvd).getroot().find("Collection").findall("DataSet")
            for d in files:
                assert (tmp_path / d.get("file")).exists()
            return len(files)
        wait_for(lambda: datasets() >= 3, timeout=30, what="3 snapshots in live.pvd")
        p.send_signal(signal.SIGINT)
        out, err = p.communicate(timeout=20)
    finally:
        if p.poll() is None:
            p.kill()
    assert p.returncode == 0, err
    assert "(interrupted)" in out
    files = ET.parse(pvd).getroot().find("Collection").findall("DataSet")
    assert len(files) >= 3
    assert "recorded to %s (%d .vtp files in " % (pvd, len(files)) in out
    for d in files:
        assert read_vtp(tmp_path / d.get("file")).GetNumberOfPoints() == 700
    assert not [f for f in os.listdir(tmp_path / "live") if not f.endswith(".vtp")]


@pytest.mark.parametrize("flags", [["--velocities", "--speed"], []])
def test_watch_npz_stacks_the_frames_as_streamed(eddy_binary, server, session, tmp_path, flags):
    snaps = watch_json(eddy_binary, server, session, tmp_path / "run.npz", "--frames", "5",
                       *flags)
    with np.load(tmp_path / "run.npz") as z:
        names = set(z.files)
        assert z["positions"].dtype == np.float32 and z["positions"].shape == (5, 700, 3)
        assert z["steps"].dtype == np.int64 and z["times"].dtype == np.float64
        assert z["sequences"].dtype == np.uint64
        for i, s in enumerate(snaps):
            assert np.array_equal(z["positions"][i], floats(s, "positions", 3))
            assert z["steps"][i] == int(s["step"])
            assert z["times"][i] == s["time"]
            assert z["sequences"][i] == int(s["sequence"])
            if flags:
                assert np.array_equal(z["velocities"][i], floats(s, "velocities", 3))
                assert np.array_equal(z["speed"][i], floats(s, "speed", 1))
    expected = {"positions", "steps", "times", "sequences"}
    assert names == (expected | {"velocities", "speed"} if flags else expected)
    assert not [f for f in os.listdir(tmp_path) if f.startswith(".")], "temporaries left"


def test_watch_npz_of_quantized16_holds_the_decoded_floats(eddy_binary, server, session,
                                                          tmp_path):
    snaps = watch_json(eddy_binary, server, session, tmp_path / "q.npz", "--frames", "2",
                       "--encoding", "quantized16")
    with np.load(tmp_path / "q.npz") as z:
        p = z["positions"]
    assert p.shape == (2, 700, 3)
    for i, s in enumerate(snaps):
        q = np.frombuffer(base64.b64decode(s["positions"]), dtype="<u2").reshape(-1, 3)
        lo = np.array([s["bounds"]["min"][a] for a in "xyz"])
        hi = np.array([s["bounds"]["max"][a] for a in "xyz"])
        assert np.array_equal(p[i], (lo + q / 65535.0 * (hi - lo)).astype(np.float32))


def test_watch_ply_is_one_snapshot_vtk_reads(eddy_binary, server, session, tmp_path):
    path = tmp_path / "one.ply"
    snaps = watch_json(eddy_binary, server, session, path, "--velocities", "--speed")
    assert len(snaps) == 1, "a .ply implies --frames 1"
    s = snaps[0]
    r = vtk.vtkPLYReader()
    r.SetFileName(str(path))
    r.Update()
    out = r.GetOutput()
    assert out.GetNumberOfPoints() == 700
    assert np.array_equal(vtk_to_numpy(out.GetPoints().GetData()), floats(s, "positions", 3))
    # vtkPLYReader keeps only the properties it knows; the rest by the header.
    data = path.read_bytes()
    header, body = data.split(b"end_header\n", 1)
    assert b"format binary_little_endian 1.0" in header
    assert b"element vertex 700" in header
    rows = np.frombuffer(body, dtype="<f4").reshape(700, 7)
    assert np.array_equal(rows[:, 3:6], floats(s, "velocities", 3))
    assert np.array_equal(rows[:, 6], floats(s, "speed", 1))
    p = run_eddy(eddy_binary, server, "watch", session.id, "--out", str(path), "--frames", "2",
                 check=False)
    assert p.returncode == 2 and "holds 1 snapshot" in p.stderr


def test_sample_velocity_vti_npy_npz_match_the_python_client(eddy_binary, server, client_module,
                                                             tmp_path):
    grid = ["--grid", "6x5x4", "--bounds", "-1,-2,-0.5:2,1,1.5"]
    for ext in ("vti", "npy", "npz"):
        run_eddy(eddy_binary, server, "sample", "velocity", *grid, "--jacobian", "--divergence",
                 "--out", str(tmp_path / ("f." + ext)))
    s = client_module.sample_velocity(grid=[(-1, 2, 6), (-2, 1, 5), (-0.5, 1.5, 4)],
                                      jacobian=True)

    a = np.load(tmp_path / "f.npy")
    assert a.dtype == s.velocity.dtype and a.shape == (6, 5, 4, 3)
    assert np.array_equal(a, s.velocity)

    with np.load(tmp_path / "f.npz") as z:
        assert np.array_equal(z["velocity"], s.velocity)
        assert np.array_equal(z["jacobian"], s.jacobian)
        assert np.array_equal(z["divergence"], s.divergence)
        for k, name in enumerate("xyz"):
            assert np.allclose(z[name], s.coords[k], rtol=0, atol=1e-15)

    r = vtk.vtkXMLImageDataReader()
    r.SetFileName(str(tmp_path / "f.vti"))
    r.Update()
    img = r.GetOutput()
    assert img.GetDimensions() == (6, 5, 4)
    assert img.GetOrigin() == pytest.approx((-1, -2, -0.5))
    assert img.GetSpacing() == pytest.approx((3 / 5, 3 / 4, 2 / 3))
    pd = img.GetPointData()
    # VTK's point id is i + nx * (j + ny * k): reshape to [k, j, i] and flip.
    def grid_order(array, tail):
        v = vtk_to_numpy(pd.GetArray(array)).reshape((4, 5, 6) + tail)
        return v.transpose((2, 1, 0) + tuple(range(3, 3 + len(tail))))
    assert np.array_equal(grid_order("velocity", (3,)), s.velocity)
    assert np.array_equal(grid_order("jacobian", (3, 3)), s.jacobian)  # J[i][j] = dv_i/dx_j
    assert np.array_equal(grid_order("divergence", ()), s.divergence)
    # A world point VTK finds is the grid sample there.
    pid = img.FindPoint(2.0, -2.0, 1.5)
    assert np.array_equal(vtk_to_numpy(pd.GetArray("velocity"))[pid], s.velocity[5, 0, 3])


def test_sample_velocity_2d_vti_pads_to_three_components(eddy_binary, server, tmp_path):
    run_eddy(eddy_binary, server, "sample", "velocity", "--dimension", "2", "--grid", "7x3",
             "--jacobian", "--out", str(tmp_path / "f2.vti"))
    r = vtk.vtkXMLImageDataReader()
    r.SetFileName(str(tmp_path / "f2.vti"))
    r.Update()
    img = r.GetOutput()
    assert img.GetDimensions() == (7, 3, 1)
    v = vtk_to_numpy(img.GetPointData().GetArray("velocity"))
    j = vtk_to_numpy(img.GetPointData().GetArray("jacobian")).reshape(-1, 3, 3)
    assert v.shape == (21, 3) and np.all(v[:, 2] == 0) and np.any(v[:, :2] != 0)
    assert np.all(j[:, 2, :] == 0) and np.all(j[:, :, 2] == 0)


@pytest.mark.parametrize("command", [["watch", "SESSION", "--frames", "1"],
                                     ["sample", "velocity", "--grid", "4x4x4"]])
def test_bad_out_paths_fail_clearly_and_leave_nothing_claiming_to_be_valid(
        eddy_binary, server, session, tmp_path, command):
    command = [session.id if a == "SESSION" else a for a in command]
    exts = ["pvd", "npz", "ply"] if command[0] == "watch" else ["vti", "npy", "npz"]
    for ext in exts:
        in_the_way = tmp_path / ("dir." + ext)
        in_the_way.mkdir()
        p = run_eddy(eddy_binary, server, *command, "--out", str(in_the_way), check=False)
        assert p.returncode == 1 and "is a directory" in p.stderr, p.stderr
        missing = tmp_path / "no" / ("x." + ext)
        p = run_eddy(eddy_binary, server, *command, "--out", str(missing), check=False)
        assert p.returncode == 1 and "cannot " in p.stderr, p.stderr
        assert not (tmp_path / "no").exists()
    p = run_eddy(eddy_binary, server, *command, "--out", str(tmp_path / "x.vtk"), check=False)
    assert p.returncode == 2 and "x.vtk" in p.stderr
    assert sorted(os.listdir(tmp_path)) == sorted("dir." + e for e in exts)
    for e in exts:
        assert os.listdir(tmp_path / ("dir." + e)) == []


def test_watch_pvd_beside_a_file_named_like_its_directory_fails(eddy_binary, server, session,
                                                               tmp_path):
    (tmp_path / "run").write_text("not a directory")
    p = run_eddy(eddy_binary, server, "watch", session.id, "--frames", "1", "--out",
                 str(tmp_path / "run.pvd"), check=False)
    assert p.returncode == 1 and "is not a directory" in p.stderr, p.stderr
    assert not (tmp_path / "run.pvd").exists()
