#include "trbvh/no_init_vector.hpp"

#include <cstdint>
#include <cstdlib>
#include <mutex>
#include <utility>
#include <vector>

#if defined(__linux__)
#include <sys/mman.h>
#endif

namespace trbvh {

namespace {

constexpr std::size_t kHugePage = std::size_t{2} << 20;

std::size_t mapped_size(std::size_t bytes) { return (bytes + kHugePage - 1) / kHugePage * kHugePage; }

#if defined(__linux__)

/// Released blocks kept mapped for the next build, up to kPoolBytes in all: a build that sizes its arrays as
/// the previous one did (the same mesh again, or one of similar size) then finds its pages already faulted
/// in. Blocks are reused only at their exact mapped size; beyond the cap the oldest are unmapped.
constexpr std::size_t kPoolBytes = std::size_t{512} << 20;

struct BlockPool {
    std::mutex mutex;
    std::vector<std::pair<void*, std::size_t>> blocks;  ///< oldest first
    std::size_t bytes = 0;
};

BlockPool& block_pool() {
    static BlockPool* pool = new BlockPool;  // never destroyed: blocks may be released during static destruction
    return *pool;
}

#endif

}  // namespace

#if defined(__linux__)

void* allocate_large_block(std::size_t bytes) {
    const std::size_t size = mapped_size(bytes);
    {
        BlockPool& pool = block_pool();
        std::lock_guard<std::mutex> lock(pool.mutex);
        for (std::size_t i = pool.blocks.size(); i-- > 0;) {
            if (pool.blocks[i].second != size) continue;
            void* p = pool.blocks[i].first;
            pool.blocks.erase(pool.blocks.begin() + static_cast<std::ptrdiff_t>(i));
            pool.bytes -= size;
            return p;
        }
    }
    // One huge page more than needed, the ends unmapped so that the block starts on a 2 MiB boundary.
    void* raw = mmap(nullptr, size + kHugePage, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
    if (raw == MAP_FAILED) throw std::bad_alloc();
    const std::uintptr_t begin = reinterpret_cast<std::uintptr_t>(raw);
    const std::uintptr_t aligned = (begin + kHugePage - 1) / kHugePage * kHugePage;
    if (aligned > begin) munmap(raw, aligned - begin);
    const std::uintptr_t end = begin + size + kHugePage;
    if (end > aligned + size) munmap(reinterpret_cast<void*>(aligned + size), end - (aligned + size));
    void* p = reinterpret_cast<void*>(aligned);
#ifdef MADV_HUGEPAGE
    madvise(p, size, MADV_HUGEPAGE);  // advice only: without transparent huge pages the block keeps 4 KiB pages
#endif
    return p;
}

void release_large_block(void* p, std::size_t bytes) noexcept {
    const std::size_t size = mapped_size(bytes);
    if (size > kPoolBytes) {
        munmap(p, size);
        return;
    }
    BlockPool& pool = block_pool();
    std::lock_guard<std::mutex> lock(pool.mutex);
    while (pool.bytes + size > kPoolBytes) {
        munmap(pool.blocks.front().first, pool.blocks.front().second);
        pool.bytes -= pool.blocks.front().second;
        pool.blocks.erase(pool.blocks.begin());
    }
    try {
        pool.blocks.emplace_back(p, size);
        pool.bytes += size;
    } catch (...) {
        munmap(p, size);
    }
}

#else

void* allocate_large_block(std::size_t bytes) {
    void* p = std::malloc(bytes);
    if (p == nullptr) throw std::bad_alloc();
    return p;
}

void release_large_block(void* p, std::size_t) noexcept { std::free(p); }

#endif

}  // namespace trbvh
