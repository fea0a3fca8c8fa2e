#include "reference/object_split_sweep.hpp"

#include <algorithm>
#include <cstdlib>

#include "cpu/radix_sort.hpp"

namespace trbvh::cpu {

SweepOrders sorted_by_centroid(const std::vector<SweepItem>& items, int threads) {
    const std::int64_t n = static_cast<std::int64_t>(items.size());
    SweepOrders orders;
    NoInitVector<std::uint64_t> keys(items.size());
    NoInitVector<std::int32_t> index(items.size());
    for (int axis = 0; axis < 3; ++axis) {
#pragma omp parallel for num_threads(threads) schedule(static)
        for (std::int64_t i = 0; i < n; ++i) {
            keys[i] = centroid_key(items[i].box, axis);
            index[i] = static_cast<std::int32_t>(i);
        }
        // Stable, so that equal centroids stay in id order: the sweep's total order.
        radix_sort_pairs(keys, index, 32, threads);
        std::vector<SweepItem>& order = orders[axis];
        order.resize(items.size());
#pragma omp parallel for num_threads(threads) schedule(static)
        for (std::int64_t i = 0; i < n; ++i) order[i] = items[index[i]];
    }
    return orders;
}

ObjectSplit find_object_split(const std::array<const SweepItem*, 3>& orders, std::int32_t n, float* scratch) {
    ObjectSplit best;
    best.cost = -1;
    double middle_cost = 0;  // the cut of orders[0] at n/2, taken when the node has no plane
    for (int axis = 0; axis < 3; ++axis) {
        const SweepItem* items = orders[axis];
        // Suffix sweep: scratch[i] = A(items[i..n)).
        Aabb right = Aabb::empty();
        for (std::int32_t i = n - 1; i >= 1; --i) {
            right.grow(items[i].box);
            scratch[i] = right.half_area();
        }
        // Prefix sweep: the plane before items[i], where the centroid changes, costs
        // A(items[0..i))·i + A(items[i..n))·(n-i).
        Aabb left = Aabb::empty();
        double axis_cost = -1;
        std::int32_t axis_position = 1;
        // Twice the centroid, compared as floats: equal exactly where centroid_key is (-0 == +0).
        float previous = axis_of(items[0].box.lo, axis) + axis_of(items[0].box.hi, axis);
        for (std::int32_t i = 1; i < n; ++i) {
            left.grow(items[i - 1].box);
            const double cost = static_cast<double>(left.half_area()) * i + static_cast<double>(scratch[i]) * (n - i);
            if (axis == 0 && i == n / 2) middle_cost = cost;
            const float centroid = axis_of(items[i].box.lo, axis) + axis_of(items[i].box.hi, axis);
            const bool plane = centroid != previous;
            previous = centroid;
            if (plane && (axis_cost < 0 || cost < axis_cost ||
                          (cost == axis_cost && std::abs(2 * i - n) < std::abs(2 * axis_position - n)))) {
                axis_cost = cost;
                axis_position = i;
            }
        }
        if (axis_cost >= 0 && (best.cost < 0 || axis_cost < best.cost)) {
            best.axis = axis;
            best.position = axis_position;
            best.cost = axis_cost;
        }
    }
    if (best.cost < 0) {
        best.axis = 0;
        best.position = n / 2;
        best.cost = middle_cost;
    }
    return best;
}

Aabb bounds_of(const SweepItem* items, std::int32_t n) {
    Aabb b = Aabb::empty();
    for (std::int32_t i = 0; i < n; ++i) b.grow(items[i].box);
    return b;
}

void partition_stable(SweepItem* items, std::int32_t n, int split_axis, const SweepItem& pivot, SweepItem* scratch) {
    std::int32_t left = 0, right = 0;
    for (std::int32_t i = 0; i < n; ++i) {
        if (sweep_before(items[i], pivot, split_axis))
            items[left++] = items[i];
        else
            scratch[right++] = items[i];
    }
    std::copy(scratch, scratch + right, items + left);
}

}  // namespace trbvh::cpu
