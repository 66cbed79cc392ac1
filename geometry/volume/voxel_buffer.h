#pragma once
// VoxelBuffer: the storage of a volume's samples. A std::vector whose big blocks are aligned to
// 2 MiB and advised to use transparent huge pages (Linux, THP "madvise" or "always"), because
// filling a fresh 512^3 int16 volume with 4 KiB pages takes 65 536 page faults, ~0.7 s on a
// virtual machine, against ~0.03 s with 128 huge pages. Elsewhere, or with THP off, it is a plain
// aligned allocation.

#include <cstddef>
#include <cstdint>
#include <new>
#include <vector>

namespace crownprep::geo {

namespace detail {
/// Blocks of at least this many bytes get huge-page treatment.
inline constexpr std::size_t kHugeBlockBytes = std::size_t{4} << 20;
void* allocate_voxel_block(std::size_t bytes);  ///< throws std::bad_alloc
void free_voxel_block(void* block, std::size_t bytes) noexcept;
}  // namespace detail

/// std::allocator with huge-page-friendly big blocks (see the file comment).
template <class T>
struct VoxelAllocator {
    using value_type = T;
    VoxelAllocator() noexcept = default;
    template <class U>
    VoxelAllocator(const VoxelAllocator<U>&) noexcept {}
    T* allocate(std::size_t n) {
        if (n > std::size_t(-1) / sizeof(T)) throw std::bad_array_new_length();
        return static_cast<T*>(detail::allocate_voxel_block(n * sizeof(T)));
    }
    void deallocate(T* p, std::size_t n) noexcept { detail::free_voxel_block(p, n * sizeof(T)); }
    template <class U>
    bool operator==(const VoxelAllocator<U>&) const noexcept {
        return true;
    }
};

/// HU samples of a volume.
using VoxelBuffer = std::vector<std::int16_t, VoxelAllocator<std::int16_t>>;

}  // namespace crownprep::geo
