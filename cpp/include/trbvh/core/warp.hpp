// The lane abstraction of §4.4–4.5: one treelet is processed by a group of 32 lanes that hold one node
// each, read each other's values by shuffles and agree on choices by ballots and reductions.
//
// The treelet code (treelet_*.hpp) is written once as a template over a Warp type with this interface:
//
//   W::kWidth                       32
//   W::Lanes<T>                     one T per lane; lanes[l] is lane l's value. Code may only touch the
//                                   running lane's own element (on the GPU a Lanes<T> is one register).
//   w.for_each_lane(f)              runs f(lane) for every lane: one step of the lanes in lockstep. Inside f a
//                                   lane writes only its own Lanes elements and scratch addresses no other
//                                   lane touches in that step; every cross-lane read goes through the
//                                   collectives below, which are called by all lanes, outside for_each_lane.
//   w.broadcast(v, src)             v[src], the same value in every lane (a shuffle from one source lane).
//   w.ballot(pred)                  bit l set when pred[l]: the lanes' votes as one mask.
//   w.reduce_min(v, g) / reduce_max within aligned groups of g lanes (g a power of two up to 32) every
//                                   lane gets its group's minimum/maximum, by the butterfly of shuffle-xor
//                                   steps, offsets 1, 2, 4, ... (same operand order on every backend).
//   w.sync()                        makes the scratch writes of earlier steps visible to all lanes.
//
// Values that every lane computes identically ("uniform" values: loop counters, broadcast results) are
// plain variables. On the CPU, EmulatedWarp below runs the lanes one after another inside each step,
// which is exactly lockstep because no lane reads another's step results until the next collective. On
// CUDA the same code compiles against a warp type whose Lanes<T> is a register, for_each_lane calls
// f(laneid) once, and the collectives are __shfl_sync / __shfl_xor_sync / __ballot_sync / __syncwarp.
// The butterfly order keeps the reductions bit-identical between the two, even for -0/+0 ties.
#pragma once

#include <cstdint>

#include "trbvh/core/hd.hpp"

namespace trbvh {

constexpr int kWarpWidth = 32;

/// Index of the lowest set bit of a ballot mask (the lowest voting lane); mask must not be 0.
TRBVH_HD int lowest_lane(std::uint32_t mask) {
#if defined(__CUDA_ARCH__)
    return __ffs(static_cast<int>(mask)) - 1;
#else
    return __builtin_ctz(mask);
#endif
}

/// A 32-lane warp emulated on one CPU thread: lane values are arrays, a step is a loop over lanes,
/// a shuffle is an indexed read and a ballot builds the mask bit by bit.
struct EmulatedWarp {
    static constexpr int kWidth = kWarpWidth;

    template <class T>
    struct Lanes {
        T v[kWarpWidth];
        TRBVH_HD T& operator[](int lane) { return v[lane]; }
        TRBVH_HD const T& operator[](int lane) const { return v[lane]; }
    };

    template <class F>
    TRBVH_HD void for_each_lane(F&& f) {
        for (int lane = 0; lane < kWidth; ++lane) f(lane);
    }

    template <class T>
    TRBVH_HD T broadcast(const Lanes<T>& v, int src) const {
        return v[src];
    }

    TRBVH_HD std::uint32_t ballot(const Lanes<bool>& pred) const {
        std::uint32_t mask = 0;
        for (int lane = 0; lane < kWidth; ++lane) mask |= static_cast<std::uint32_t>(pred[lane]) << lane;
        return mask;
    }

    TRBVH_HD Lanes<float> reduce_min(const Lanes<float>& v, int group) const {
        return butterfly(v, group, [](float own, float other) { return fmin_hd(own, other); });
    }

    TRBVH_HD Lanes<float> reduce_max(const Lanes<float>& v, int group) const {
        return butterfly(v, group, [](float own, float other) { return fmax_hd(own, other); });
    }

    TRBVH_HD void sync() const {}

private:
    /// Shuffle-xor butterfly: at each offset every lane combines its value with its partner's, all lanes
    /// reading the values of the previous offset.
    template <class Op>
    TRBVH_HD static Lanes<float> butterfly(Lanes<float> v, int group, Op op) {
        for (int offset = 1; offset < group; offset *= 2) {
            Lanes<float> next;
            for (int lane = 0; lane < kWidth; ++lane) next[lane] = op(v[lane], v[lane ^ offset]);
            v = next;
        }
        return v;
    }
};

}  // namespace trbvh
