"""The C++ library for other projects: `cmake --install` into a fresh prefix, then examples/cpp, an outside project
(find_package(trbvh CONFIG REQUIRED), trbvh::trbvh), configured, built and run against it.

Compiles the library once more (CPU backend only), so the install runs once per session for all tests here."""

from __future__ import annotations

import os
import shutil
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def _compiler() -> str | None:
    for name in (os.environ.get("CXX"), "c++", "g++", "clang++"):
        if name and shutil.which(name):
            return shutil.which(name)
    return None


def _run(args: list, log: Path) -> None:
    with open(log, "a") as out:
        out.write("$ " + " ".join(map(str, args)) + "\n")
        out.flush()
        done = subprocess.run(list(map(str, args)), stdout=out, stderr=subprocess.STDOUT)
    if done.returncode != 0:
        pytest.fail(f"{' '.join(map(str, args))} failed (exit {done.returncode}):\n{log.read_text()[-6000:]}")


def _configure(source: Path, build: Path, log: Path, *defines: str) -> None:
    generator = ["-G", "Ninja"] if shutil.which("ninja") else []
    _run(["cmake", "-S", source, "-B", build, *generator, "-DCMAKE_BUILD_TYPE=Release", *defines], log)


@pytest.fixture(scope="module")
def installed(tmp_path_factory) -> Path:
    """The prefix where the library, its headers and its CMake package were installed."""
    if shutil.which("cmake") is None:
        pytest.skip("cmake is not on PATH")
    if _compiler() is None:
        pytest.skip("no C++ compiler found (CXX, c++, g++, clang++)")
    work = tmp_path_factory.mktemp("cpp_package")
    log, prefix = work / "build.log", work / "prefix"
    _configure(ROOT, work / "build", log, "-DTRBVH_CUDA=OFF", "-DTRBVH_PYTHON=OFF")
    _run(["cmake", "--build", work / "build", "--parallel", "2"], log)
    _run(["cmake", "--install", work / "build", "--prefix", prefix], log)
    return prefix


def _outside_project(source: Path, program: str, prefix: Path, work: Path) -> list[str]:
    """Configures and builds `source` against the installed package alone, runs `program`; its lines."""
    log = work / "build.log"
    _configure(source, work / "build", log, f"-DCMAKE_PREFIX_PATH={prefix}")
    _run(["cmake", "--build", work / "build"], log)
    done = subprocess.run([str(work / "build" / program)], capture_output=True, text=True, timeout=60)
    assert done.returncode == 0, done.stderr
    return done.stdout.splitlines()


@pytest.fixture(scope="module")
def example_output(installed, tmp_path_factory) -> list[str]:
    """The lines examples/cpp prints."""
    return _outside_project(ROOT / "examples" / "cpp", "trace_cube", installed, tmp_path_factory.mktemp("example"))


@pytest.fixture(scope="module")
def bad_input_answers(installed, tmp_path_factory) -> dict[str, str]:
    """case -> what the C++ API answered, from tests/cpp_api/bad_input.cpp."""
    lines = _outside_project(Path(__file__).parent / "cpp_api", "bad_input", installed,
                             tmp_path_factory.mktemp("bad_input"))
    return dict(line.split(": ", 1) for line in lines)


def test_install_puts_headers_library_and_cmake_package_in_place(installed):
    for header in ("trbvh.hpp", "build.hpp", "bvh.hpp", "config.hpp", "mesh.hpp", "trace.hpp", "trace_copy.hpp",
                   "valid_triangles.hpp", "core/aabb.hpp", "core/traversal.hpp", "core/intersect.hpp"):
        assert (installed / "include" / "trbvh" / header).is_file(), header
    libs = list(installed.glob("lib*/libtrbvh.a"))
    assert libs, "libtrbvh.a is not installed"
    package = libs[0].parent / "cmake" / "trbvh"
    for name in ("trbvhConfig.cmake", "trbvhConfigVersion.cmake", "trbvhTargets.cmake"):
        assert (package / name).is_file(), name
    assert "find_dependency(OpenMP" in (package / "trbvhConfig.cmake").read_text()


def test_example_builds_a_bvh_over_the_cube(example_output):
    assert example_output[0].startswith("built trbvh: 12 triangles, ")


def test_example_hits_the_faces_its_rays_point_at(example_output):
    assert example_output[1:6] == [
        "ray 0: triangle 0 at t = 4.000 (u = 0.250, v = 0.625), occluded within t <= 3: no",
        "ray 1: triangle 3 at t = 4.000 (u = 0.375, v = 0.250), occluded within t <= 3: no",
        "ray 2: triangle 11 at t = 2.000 (u = 0.500, v = 0.250), occluded within t <= 3: yes",
        "ray 3: triangle 2 at t = 0.500 (u = 0.550, v = 0.350), occluded within t <= 3: yes",
        "ray 4: miss, occluded within t <= 3: no",
    ]


def test_example_rejects_a_bad_index_and_skips_it_on_request(example_output):
    assert example_output[6:] == [
        "rejected: faces: row 5 has index 8 out of range for 8 vertices",
        "skipped 1 triangle(s), 11 in the BVH",
    ]


@pytest.mark.parametrize("case, message", [
    ("null vertices", "vertices: null pointer for 3 vertices"),
    ("null faces", "faces: null pointer for 1 triangles"),
    ("null faces skipped", "faces: null pointer for 1 triangles"),
    ("nan vertex", "vertices: row 2 is not finite"),
    ("index out of range", "faces: row 0 has index 3 out of range for 3 vertices"),
    ("treelet_size", "treelet_size must be between 3 and 8, got 2"),
    ("gamma", "gamma must be >= treelet_size"),
    ("rounds", "rounds must be >= 0, got -1"),
    ("ci", "ci must be a positive finite number"),
    ("threads", "threads must be between 1 and 1024 (or 0 for all), got -2"),
    ("threads above kMaxThreads", "threads must be between 1 and 1024 (or 0 for all), got 1025"),
    ("split_budget", "split_budget: builder 'sbvh' takes no pre-split references"),
    ("builder value", "builder: not one of the Builder values, got 9"),
    ("invalid value", "invalid: not one of the InvalidTriangles values, got 7"),
    ("builder name", "builder: unknown builder 'octree'"),
    ("invalid name", "invalid: unknown policy 'ignore' (available: raise, skip)"),
    ("null origins", "rays.origins: null pointer for 1 rays"),
    ("null directions", "rays.directions: null pointer for 1 rays"),
    ("null hits", "hits.v: null pointer for 1 rays"),
    ("null occluded output", "out: null pointer for 1 rays"),
    ("trace threads", "threads must be between 1 and 1024 (or 0 for all), got -1"),
    ("trace threads above kMaxThreads", "threads must be between 1 and 1024 (or 0 for all), got 1025"),
])
def test_cpp_api_throws_invalid_argument_naming_the_bad_input(bad_input_answers, case, message):
    assert bad_input_answers[case].startswith(message), bad_input_answers[case]


@pytest.mark.parametrize("case", ["empty batch with null arrays", "valid ray"])
def test_cpp_api_accepts_good_input(bad_input_answers, case):
    assert bad_input_answers[case] == "no exception"
