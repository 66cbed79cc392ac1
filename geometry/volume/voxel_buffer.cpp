#include "geometry/volume/voxel_buffer.h"

#if defined(__linux__)
#include <sys/mman.h>
#endif

namespace crownprep::geo::detail {

namespace {
constexpr std::size_t kHugePage = std::size_t{2} << 20;
}

void* allocate_voxel_block(std::size_t bytes) {
    if (bytes < kHugeBlockBytes) return ::operator new(bytes);
    const std::size_t rounded = (bytes + kHugePage - 1) / kHugePage * kHugePage;
    void* block = ::operator new(rounded, std::align_val_t(kHugePage));
#if defined(__linux__) && defined(MADV_HUGEPAGE)
    // A hint: ignored (harmlessly) where THP is off. Before the first touch, so the first
    // faults already get huge pages.
    ::madvise(block, rounded, MADV_HUGEPAGE);
#endif
    return block;
}

void free_voxel_block(void* block, std::size_t bytes) noexcept {
    if (!block) return;
    if (bytes < kHugeBlockBytes) {
        ::operator delete(block);
        return;
    }
    ::operator delete(block, std::align_val_t(kHugePage));
}

}  // namespace crownprep::geo::detail
