#include "trbvh/no_init_vector.hpp"

#include <cstdint>
#include <cstdlib>
#include <iterator>
#include <list>
#include <mutex>
#include <unordered_map>

#if defined(__linux__)
#include <sys/mman.h>
#endif

namespace trbvh {

namespace {

constexpr std::size_t kHugePage = std::size_t{2} << 20;
constexpr std::size_t kDefaultCacheBytes = std::size_t{1} << 30;

/// Blocks from 16 MiB up are whole huge pages; smaller ones whole 64 KiB, so that a 1 MiB block does not take 2.
std::size_t mapped_size(std::size_t bytes) {
    const std::size_t unit = bytes >= (std::size_t{16} << 20) ? kHugePage : std::size_t{64} << 10;
    return (bytes + unit - 1) / unit * unit;
}

#if defined(__linux__)

void* map_block(std::size_t size) {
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

void unmap_block(void* p, std::size_t size) noexcept { munmap(p, size); }

#else

void* map_block(std::size_t size) {
    void* p = std::malloc(size);
    if (p == nullptr) throw std::bad_alloc();
    return p;
}

void unmap_block(void* p, std::size_t) noexcept { std::free(p); }

#endif

/// TRBVH_BLOCK_CACHE_MB where it is a whole number of MiB (digits only), else the default.
std::size_t initial_cache_limit() {
    const char* mb = std::getenv("TRBVH_BLOCK_CACHE_MB");
    if (mb == nullptr || *mb < '0' || *mb > '9') return kDefaultCacheBytes;
    char* end = nullptr;
    const unsigned long long v = std::strtoull(mb, &end, 10);
    if (*end != '\0' || v > (SIZE_MAX >> 20)) return kDefaultCacheBytes;
    return static_cast<std::size_t>(v) << 20;
}

struct Block {
    void* p;
    std::size_t size;  ///< mapped bytes
};

/// The large blocks in use, with their mapped sizes (a block taken from the cache may be larger than its
/// request), and the released ones kept for reuse, the most recently released first.
class BlockCache {
public:
    void* allocate(std::size_t size) {
        {
            std::lock_guard<std::mutex> lock(mutex_);
            auto best = blocks_.end();
            for (auto it = blocks_.begin(); it != blocks_.end(); ++it)
                if (it->size >= size && it->size <= 2 * size && (best == blocks_.end() || it->size < best->size))
                    best = it;
            if (best != blocks_.end()) {
                void* p = best->p;
                in_use_[p] = best->size;
                held_ -= best->size;
                blocks_.erase(best);
                return p;
            }
        }
        void* p = nullptr;
        try {
            p = map_block(size);
        } catch (const std::bad_alloc&) {  // out of memory: give the kept blocks back and try once more
            trim_to(0);
            p = map_block(size);
        }
        try {
            std::lock_guard<std::mutex> lock(mutex_);
            in_use_[p] = size;
        } catch (...) {
            unmap_block(p, size);
            throw;
        }
        return p;
    }

    /// Keeps the block if the limit allows, dropping the least recently released ones to make room, and
    /// unmaps it otherwise.
    void release(void* p) noexcept {
        std::list<Block> dropped;
        bool kept = false;
        std::size_t size = 0;
        {
            std::lock_guard<std::mutex> lock(mutex_);
            const auto found = in_use_.find(p);
            size = found->second;
            in_use_.erase(found);
            if (size <= limit_) {
                try {
                    blocks_.push_front({p, size});
                    held_ += size;
                    kept = true;
                } catch (...) {  // no memory for the list entry: the block goes back to the system
                }
                while (held_ > limit_) drop_oldest(dropped);
            }
        }
        if (!kept) unmap_block(p, size);
        for (const Block& b : dropped) unmap_block(b.p, b.size);
    }

    void set_limit(std::size_t bytes) {
        {
            std::lock_guard<std::mutex> lock(mutex_);
            limit_ = bytes;
        }
        trim_to(bytes);
    }

    /// Unmaps the least recently released blocks until at most `bytes` are kept.
    void trim_to(std::size_t bytes) {
        std::list<Block> dropped;
        {
            std::lock_guard<std::mutex> lock(mutex_);
            while (held_ > bytes) drop_oldest(dropped);
        }
        for (const Block& b : dropped) unmap_block(b.p, b.size);
    }

    std::size_t limit() {
        std::lock_guard<std::mutex> lock(mutex_);
        return limit_;
    }

    std::size_t held() {
        std::lock_guard<std::mutex> lock(mutex_);
        return held_;
    }

private:
    void drop_oldest(std::list<Block>& dropped) {
        held_ -= blocks_.back().size;
        dropped.splice(dropped.end(), blocks_, std::prev(blocks_.end()));
    }

    std::mutex mutex_;
    std::unordered_map<void*, std::size_t> in_use_;
    std::list<Block> blocks_;
    std::size_t held_ = 0;
    std::size_t limit_ = initial_cache_limit();
};

/// Never destroyed: vectors in static storage may release blocks during exit, after a local static would
/// be gone. The kept blocks go back to the system with the process.
BlockCache& cache() {
    static BlockCache* c = new BlockCache();
    return *c;
}

}  // namespace

void* allocate_large_block(std::size_t bytes) { return cache().allocate(mapped_size(bytes)); }

void release_large_block(void* p, std::size_t) noexcept { cache().release(p); }

void set_block_cache_limit(std::size_t bytes) { cache().set_limit(bytes); }
std::size_t block_cache_limit() { return cache().limit(); }
std::size_t cached_block_bytes() { return cache().held(); }
void release_cached_blocks() { cache().trim_to(0); }

}  // namespace trbvh
