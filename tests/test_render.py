"""Images through the library's own ray queries (trbvh.render, `trbvh render`) and the traversal step counts
behind the heat map (Bvh.intersect(count_steps=True))."""

import numpy as np
import pytest

import trbvh
from trbvh.camera import Camera, frame_camera
from trbvh.cli import main
from trbvh.render import ambient_occlusion, traversal_steps


@pytest.fixture(scope="module")
def town():
    mesh = trbvh.demo_scene(4000)
    return mesh, trbvh.build(mesh.vertices, mesh.faces)


def box_on_ground():
    """A ground square of 2 triangles (z = 0, [-10, 10]²) and a closed cube [-1, 1]² × [0, 2] standing on it."""
    ground = np.array([[-10, -10, 0], [10, -10, 0], [10, 10, 0], [-10, 10, 0]], dtype=np.float32)
    cube = np.array([[x, y, z] for z in (0, 2) for y in (-1, 1) for x in (-1, 1)], dtype=np.float32)
    quads = [[0, 1, 3, 2], [4, 5, 7, 6], [0, 1, 5, 4], [2, 3, 7, 6], [0, 2, 6, 4], [1, 3, 7, 5]]
    faces = [[0, 1, 2], [0, 2, 3]] + [[4 + q[0], 4 + q[i], 4 + q[i + 1]] for q in quads for i in (1, 2)]
    return trbvh.Mesh(np.concatenate([ground, cube]), np.array(faces, dtype=np.int32))


def test_ambient_occlusion_darkens_the_ground_beside_a_box():
    mesh = box_on_ground()
    bvh = trbvh.build(mesh.vertices, mesh.faces)
    camera = Camera(eye=(0.0, 0.0, 30.0), target=(0.0, 0.0, 0.0), up=(0.0, 1.0, 0.0), fov=40.0)
    image = ambient_occlusion(bvh, mesh, camera, 101, 101, samples=64, radius=3.0)
    assert image.shape == (101, 101) and image.dtype == np.float32
    assert np.all((image >= 0) & (image <= 1))
    # Looking straight down: the top of the box and the open ground far from it see the whole sky (brightness
    # 0.35 + 0.65·cos of the camera ray, 1 at normal incidence); the ground right beside the box is occluded.
    assert image[50, 50] == pytest.approx(1.0, abs=1e-6)
    o, d = camera.rays(101, 101)
    cos_far = -float(d[50 * 101 + 95, 2])
    far, near = image[50, 95], image[50, 58]
    assert far == pytest.approx(0.35 + 0.65 * cos_far, abs=1e-5)
    assert 0.3 < near < far - 0.1


def test_ambient_occlusion_of_a_scene_has_structure(town):
    mesh, bvh = town
    camera = frame_camera(mesh.vertices)
    image = ambient_occlusion(bvh, mesh, camera, 80, 60, samples=4)
    assert image.shape == (60, 80)
    background = image == 1.0
    assert 0.05 < background.mean() < 0.95
    assert image.std() > 0.1 and len(np.unique(np.round(image, 2))) > 20
    again = ambient_occlusion(bvh, mesh, camera, 80, 60, samples=4)
    assert np.array_equal(image, again)  # deterministic for a seed


def test_traversal_steps_count_nodes_and_match_uncounted_hits(town):
    mesh, bvh = town
    o, d = trbvh.rays.diffuse_rays(mesh, 5000, seed=3)
    o[:10] = np.nan  # invalid rays are not traced: 0 steps
    counted = bvh.intersect(o, d, count_steps=True)
    plain = bvh.intersect(o, d)
    assert plain.steps is None and counted.steps.dtype == np.int32 and counted.steps.shape == (5000,)
    for name in ("t", "prim", "u", "v"):
        assert np.array_equal(getattr(counted, name), getattr(plain, name), equal_nan=True)
    assert np.all(counted.steps[:10] == 0) and np.all(counted.steps[10:] >= 1)
    assert counted.steps.max() <= bvh.stats["nodes"]
    with pytest.raises(TypeError, match="count_steps"):
        bvh.intersect(o, d, count_steps="yes")


def test_a_better_tree_takes_fewer_steps(town):
    mesh, _ = town
    camera = frame_camera(mesh.vertices)
    lbvh = trbvh.build(mesh.vertices, mesh.faces, builder="lbvh")
    sah = trbvh.build(mesh.vertices, mesh.faces, builder="sweep_sah")
    steps_lbvh = traversal_steps(lbvh, camera, 64, 48)
    steps_sah = traversal_steps(sah, camera, 64, 48)
    assert steps_lbvh.shape == (48, 64) and steps_lbvh.dtype == np.int32
    assert sah.sah_cost() < lbvh.sah_cost() and steps_sah.mean() < steps_lbvh.mean()


def read_png(path):
    import matplotlib.image

    return matplotlib.image.imread(path)


def test_cli_renders_ambient_occlusion_and_a_heatmap(tmp_path, capsys):
    ao, heat = tmp_path / "ao.png", tmp_path / "heat.png"
    assert main(["render", "demo", "--demo-triangles", "4000", "-o", str(ao), "--width", "64", "--height",
                 "48", "--samples", "2"]) == 0
    assert main(["render", "demo", "--demo-triangles", "4000", "-o", str(heat), "--width", "64", "--height",
                 "48", "--heatmap", "--builder", "lbvh"]) == 0
    out = " ".join(capsys.readouterr().out.split())  # rich wraps lines at 80 columns without a terminal
    assert "ambient occlusion" in out and "traversal steps per pixel" in out and "mean" in out
    gray, colour = read_png(ao), read_png(heat)
    assert gray.shape[:2] == (48, 64) and colour.shape[:2] == (48, 64)
    assert gray[..., 0].std() > 0.05 and colour[..., :3].std() > 0.05
    # The heat map's colour map shows steps as hue and brightness: background pixels (few steps) are darker.
    assert len(np.unique(colour[..., :3].reshape(-1, 3), axis=0)) > 10


def test_cli_render_with_auto_and_a_viewpoint(tmp_path, capsys, monkeypatch):
    monkeypatch.setenv("TRBVH_CACHE_DIR", str(tmp_path / "cache"))
    path = tmp_path / "view.png"
    assert main(["render", "demo", "--demo-triangles", "4000", "-o", str(path), "--width", "40", "--height", "30",
                 "--samples", "1", "--builder", "auto", "--viewpoint", "1"]) == 0
    assert read_png(path).shape[:2] == (30, 40)
    assert "builder='auto'" in " ".join(capsys.readouterr().out.split())


@pytest.mark.parametrize("args, message", [
    (["-o", "{tmp}/x.jpg"], "expected a .png"),
    (["-o", "{tmp}/no/such/folder/x.png"], "no such folder"),
    (["-o", "{tmp}/x.png", "--width", "0"], "--width"),
    (["-o", "{tmp}/x.png", "--samples", "0"], "--samples"),
    (["-o", "{tmp}/x.png", "--radius", "-1"], "radius"),
    (["-o", "{tmp}/x.png", "--viewpoint", "-1"], "--viewpoint"),
    (["-o", "{tmp}/x.png", "--max-steps", "0"], "--max-steps"),
])
def test_cli_render_refuses_bad_arguments(tmp_path, capsys, args, message):
    args = [a.replace("{tmp}", str(tmp_path)) for a in args]
    assert main(["render", "demo", "--demo-triangles", "1000", *args]) == 2
    assert message in capsys.readouterr().err


def test_cli_render_of_a_missing_file(tmp_path, capsys):
    assert main(["render", str(tmp_path / "missing.obj"), "-o", str(tmp_path / "x.png")]) == 2
    assert "no such file" in capsys.readouterr().err


def open_box(missing: int | None):
    """The six faces of the cube [-1, 1]³ as 12 triangles, less the face at +1 along axis `missing` (None: closed)."""
    corners = np.array([[x, y, z] for z in (-1, 1) for y in (-1, 1) for x in (-1, 1)], dtype=np.float32)
    faces = []
    for axis in range(3):
        for side in (0, 1):
            if axis == missing and side == 1:
                continue
            quad = [i for i in range(8) if (i >> axis) & 1 == side]  # 4 corners, in bit order
            a, b, c, d = quad
            faces += [[a, b, d], [a, d, c]]
    return trbvh.Mesh(corners, np.array(faces, dtype=np.int32))


@pytest.mark.parametrize("missing, expected", [(2, (0.0, 0.0, 1.0)), (1, (0.0, 1.0, 0.0)), (None, None)])
def test_sky_up_finds_the_opening_of_an_interior(missing, expected):
    from trbvh.camera import sky_up

    mesh = open_box(missing)
    assert sky_up(trbvh.build(mesh.vertices, mesh.faces), mesh.vertices) == expected
