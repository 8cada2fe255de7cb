// Large allocations on transparent huge pages: the pipeline's big arrays
// (dense grids, line tables, meshes) are allocated, filled and freed stage
// after stage, and on a 4 KiB page each first touch is a page fault; on
// machines whose kernel hands out huge pages only on request
// (/sys/kernel/mm/transparent_hugepage/enabled = madvise) that is a large
// share of the run (docs/evidence/page-faults.md). The hint changes no
// result. Replaces the global operator new of the command-line tool only
// (the library does not).
#include <sys/mman.h>

#include <cstdint>
#include <cstdlib>
#include <new>

namespace {

// Allocations from this size on get the hint: they span whole huge pages.
constexpr std::size_t kHugeHintBytes = std::size_t{4} << 20;
constexpr std::uintptr_t kPageBytes = 4096;

void* allocate(std::size_t bytes) {
  void* p = std::malloc(bytes == 0 ? 1 : bytes);
  if (!p) throw std::bad_alloc();
  if (bytes >= kHugeHintBytes) {
    const auto begin = (reinterpret_cast<std::uintptr_t>(p) + kPageBytes - 1) & ~(kPageBytes - 1);
    const auto end = (reinterpret_cast<std::uintptr_t>(p) + bytes) & ~(kPageBytes - 1);
    if (end > begin)
      madvise(reinterpret_cast<void*>(begin), end - begin, MADV_HUGEPAGE);  // a hint: failure is harmless
  }
  return p;
}

}  // namespace

void* operator new(std::size_t bytes) { return allocate(bytes); }
void* operator new[](std::size_t bytes) { return allocate(bytes); }
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }
