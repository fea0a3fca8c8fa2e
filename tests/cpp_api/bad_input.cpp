// Feeds the C++ API one bad input per case and prints "case: <what() of the std::invalid_argument>", or
// "case: no exception" / "case: other exception". tests/test_cpp_package.py checks each line.
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <functional>
#include <stdexcept>
#include <vector>

#include <trbvh/trbvh.hpp>

namespace {

const std::vector<float> kVertices = {0, 0, 0, 1, 0, 0, 0, 1, 0};
const std::vector<std::uint32_t> kFaces = {0, 1, 2};

trbvh::MeshView triangle() {
    trbvh::MeshView mesh;
    mesh.vertices = kVertices.data();
    mesh.num_vertices = 3;
    mesh.faces = kFaces.data();
    mesh.num_faces = 1;
    return mesh;
}

void expect(const char* name, const std::function<void()>& call) {
    try {
        call();
        std::printf("%s: no exception\n", name);
    } catch (const std::invalid_argument& e) {
        std::printf("%s: %s\n", name, e.what());
    } catch (...) {
        std::printf("%s: other exception\n", name);
    }
}

void build_with(const trbvh::MeshView& mesh, const std::function<void(trbvh::BuildConfig&)>& edit) {
    trbvh::BuildConfig config;
    edit(config);
    trbvh::build(mesh, config);
}

}  // namespace

int main() {
    const auto keep = [](trbvh::BuildConfig&) {};
    expect("null vertices", [&] {
        trbvh::MeshView mesh = triangle();
        mesh.vertices = nullptr;
        build_with(mesh, keep);
    });
    expect("null faces", [&] {
        trbvh::MeshView mesh = triangle();
        mesh.faces = nullptr;
        build_with(mesh, keep);
    });
    expect("null faces skipped", [&] {
        trbvh::MeshView mesh = triangle();
        mesh.faces = nullptr;
        build_with(mesh, [](trbvh::BuildConfig& c) { c.invalid = trbvh::InvalidTriangles::Skip; });
    });
    expect("nan vertex", [&] {
        const std::vector<float> v = {0, 0, 0, 1, 0, 0, 0, NAN, 0};
        trbvh::MeshView mesh = triangle();
        mesh.vertices = v.data();
        build_with(mesh, keep);
    });
    expect("index out of range", [&] {
        const std::vector<std::uint32_t> f = {0, 1, 3};
        trbvh::MeshView mesh = triangle();
        mesh.faces = f.data();
        build_with(mesh, keep);
    });
    expect("treelet_size", [&] { build_with(triangle(), [](trbvh::BuildConfig& c) { c.treelet_size = 2; }); });
    expect("gamma", [&] { build_with(triangle(), [](trbvh::BuildConfig& c) { c.gamma = 3; }); });
    expect("rounds", [&] { build_with(triangle(), [](trbvh::BuildConfig& c) { c.rounds = -1; }); });
    expect("ci", [&] { build_with(triangle(), [](trbvh::BuildConfig& c) { c.sah.ci = NAN; }); });
    expect("threads", [&] { build_with(triangle(), [](trbvh::BuildConfig& c) { c.threads = -2; }); });
    expect("threads above kMaxThreads", [&] {
        build_with(triangle(), [](trbvh::BuildConfig& c) { c.threads = trbvh::kMaxThreads + 1; });
    });
    expect("split_budget", [&] {
        build_with(triangle(), [](trbvh::BuildConfig& c) {
            c.builder = trbvh::Builder::Sbvh;
            c.split_budget = 0.5f;
        });
    });
    expect("builder value", [&] {
        build_with(triangle(), [](trbvh::BuildConfig& c) { c.builder = static_cast<trbvh::Builder>(9); });
    });
    expect("invalid value", [&] {
        build_with(triangle(), [](trbvh::BuildConfig& c) { c.invalid = static_cast<trbvh::InvalidTriangles>(7); });
    });
    expect("builder name", [] { trbvh::parse_builder("octree"); });
    expect("invalid name", [] { trbvh::parse_invalid_triangles("ignore"); });

    const trbvh::Bvh bvh = trbvh::build(triangle(), trbvh::BuildConfig{});
    const std::vector<float> ray = {0.2f, 0.2f, 1.0f, 0.0f, 0.0f, -1.0f};
    float t, u, v;
    std::int32_t prim;
    std::uint8_t blocked;
    const auto rays = [&] {
        trbvh::RaysView r;
        r.origins = ray.data();
        r.directions = ray.data() + 3;
        r.count = 1;
        return r;
    };
    const auto hits = [&] {
        trbvh::HitsView h;
        h.t = &t, h.prim = &prim, h.u = &u, h.v = &v;
        return h;
    };
    expect("null origins", [&] {
        trbvh::RaysView r = rays();
        r.origins = nullptr;
        trbvh::intersect(bvh, r, hits(), 0);
    });
    expect("null directions", [&] {
        trbvh::RaysView r = rays();
        r.directions = nullptr;
        trbvh::occluded(bvh, r, &blocked, 0);
    });
    expect("null hits", [&] {
        trbvh::HitsView h = hits();
        h.v = nullptr;
        trbvh::intersect(bvh, rays(), h, 0);
    });
    expect("null occluded output", [&] { trbvh::occluded(bvh, rays(), nullptr, 0); });
    expect("trace threads", [&] { trbvh::intersect(bvh, rays(), hits(), -1); });
    expect("trace threads above kMaxThreads", [&] { trbvh::occluded(bvh, rays(), &blocked, trbvh::kMaxThreads + 1); });
    expect("empty batch with null arrays", [&] { trbvh::intersect(bvh, trbvh::RaysView{}, trbvh::HitsView{}, 0); });
    expect("valid ray", [&] {
        trbvh::intersect(bvh, rays(), hits(), 0);
        if (prim != 0 || t != 1.0f) throw std::runtime_error("wrong hit");
    });
    return 0;
}
