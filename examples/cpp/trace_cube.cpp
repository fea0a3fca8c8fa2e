// trbvh from C++: build a BVH over a mesh made in code (a cube), trace a few rays, print the hits; then
// show how bad input is reported (std::invalid_argument) or left out (InvalidTriangles::Skip).
#include <cstdint>
#include <cstdio>
#include <stdexcept>
#include <vector>

#include <trbvh/trbvh.hpp>

namespace {

/// The cube [-1, 1]^3: corner i has x = bit 0, y = bit 1, z = bit 2 of i (0 → -1, 1 → +1).
std::vector<float> cube_vertices() {
    std::vector<float> v;
    for (int i = 0; i < 8; ++i)
        for (int axis = 0; axis < 3; ++axis) v.push_back((i >> axis) & 1 ? 1.0f : -1.0f);
    return v;
}

/// Two triangles per face, wound outwards: -z, +z, -y, +y, -x, +x.
std::vector<std::uint32_t> cube_faces() {
    return {0, 2, 1, 1, 2, 3,  4, 5, 6, 5, 7, 6,  0, 1, 4, 1, 5, 4,
            2, 6, 3, 3, 6, 7,  0, 4, 2, 2, 4, 6,  1, 3, 5, 3, 7, 5};
}

trbvh::MeshView mesh_view(const std::vector<float>& vertices, const std::vector<std::uint32_t>& faces) {
    trbvh::MeshView mesh;
    mesh.vertices = vertices.data();
    mesh.num_vertices = vertices.size() / 3;
    mesh.faces = faces.data();
    mesh.num_faces = faces.size() / 3;
    return mesh;
}

}  // namespace

int main() {
    const std::vector<float> vertices = cube_vertices();
    const std::vector<std::uint32_t> faces = cube_faces();
    trbvh::BuildConfig config;  // the paper's TRBVH with its defaults (n = 7, 3 rounds, γ = 7)
    const trbvh::Bvh bvh = trbvh::build(mesh_view(vertices, faces), config);
    std::printf("built %s: %zu triangles, %zu nodes, SAH cost %.3f\n", bvh.builder.c_str(), bvh.num_triangles,
                bvh.num_nodes(), bvh.sah_cost());

    // Rays as origin|direction rows: from -z, from +z, from +x, from inside, and one passing the cube by.
    const std::vector<float> rays = {0.25f, -0.5f, -5.0f, 0.0f, 0.0f, 1.0f,
                                     0.5f, 0.25f, 5.0f, 0.0f, 0.0f, -1.0f,
                                     3.0f, 0.5f, 0.5f, -1.0f, 0.0f, 0.0f,
                                     0.1f, -0.3f, 0.0f, 0.0f, 0.0f, 2.0f,
                                     0.0f, 3.0f, 0.0f, 1.0f, 0.0f, 0.0f};
    const std::size_t n = rays.size() / 6;
    trbvh::RaysView view;
    view.origins = rays.data();
    view.directions = rays.data() + 3;
    view.origin_stride = view.direction_stride = 6;
    view.count = n;  // tmin and tmax left null: [0, +inf) for every ray
    std::vector<float> t(n), u(n), v(n);
    std::vector<std::int32_t> prim(n);
    trbvh::HitsView hits;
    hits.t = t.data();
    hits.prim = prim.data();
    hits.u = u.data();
    hits.v = v.data();
    trbvh::intersect(bvh, view, hits, 0);

    const float tmax = 3.0f;  // one value for all rays (stride 0)
    view.tmax = &tmax;
    std::vector<std::uint8_t> blocked(n);
    trbvh::occluded(bvh, view, blocked.data(), 0);

    for (std::size_t i = 0; i < n; ++i) {
        if (prim[i] < 0)
            std::printf("ray %zu: miss, occluded within t <= 3: %s\n", i, blocked[i] ? "yes" : "no");
        else
            std::printf("ray %zu: triangle %d at t = %.3f (u = %.3f, v = %.3f), occluded within t <= 3: %s\n", i,
                        prim[i], t[i], u[i], v[i], blocked[i] ? "yes" : "no");
    }

    // Bad input: an index out of range is an error by default...
    std::vector<std::uint32_t> broken = faces;
    broken[3 * 5 + 1] = 8;
    try {
        trbvh::build(mesh_view(vertices, broken), config);
    } catch (const std::invalid_argument& e) {
        std::printf("rejected: %s\n", e.what());
    }
    // ...or, with InvalidTriangles::Skip, the triangle is left out and the others keep their indices.
    config.invalid = trbvh::InvalidTriangles::Skip;
    const trbvh::Bvh skipped = trbvh::build(mesh_view(vertices, broken), config);
    std::printf("skipped %zu triangle(s), %zu in the BVH\n", skipped.num_skipped, skipped.num_triangles);
    return 0;
}
