#include "trbvh/bvh.hpp"

#include <algorithm>

namespace trbvh {

void Bvh::resize_nodes(std::size_t n) {
    box.resize(n);
    left.resize(n);
    right.resize(n);
    prim_start.resize(n);
    prim_count.resize(n);
}

std::size_t Bvh::num_leaves() const {
    return static_cast<std::size_t>(std::count(left.begin(), left.end(), -1));
}

int Bvh::depth() const {
    // Pre-order: a parent precedes its children, so depths fill in one forward pass.
    std::vector<int> d(num_nodes(), 0);
    int deepest = 0;
    for (std::size_t i = 0; i < num_nodes(); ++i) {
        if (left[i] < 0) continue;
        d[left[i]] = d[right[i]] = d[i] + 1;
        deepest = std::max(deepest, d[i] + 1);
    }
    return deepest;
}

double Bvh::sah_cost() const {
    if (num_nodes() == 0) return 0.0;
    const double root_area = box[0].half_area();
    double internal = 0.0, leaves = 0.0;
    for (std::size_t i = 0; i < num_nodes(); ++i) {
        const double a = root_area > 0 ? box[i].half_area() / root_area : 1.0;
        if (left[i] < 0)
            leaves += a * prim_count[i];
        else
            internal += a;
    }
    return sah.ci * internal + sah.ct * leaves;
}

}  // namespace trbvh
