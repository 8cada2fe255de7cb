#pragma once
// The thread count each module gives its tbb::task_arena: what the caller
// asked for (> 0), but never more than the cores TBB sees, since asking for
// more only makes TBB print a warning on stderr (the library never prints);
// 0 = all cores.
#include <algorithm>

#include <tbb/info.h>
#include <tbb/task_arena.h>

namespace holefill {

inline int arena_threads(int requested) {
  return requested > 0 ? std::min(requested, tbb::info::default_concurrency()) : tbb::task_arena::automatic;
}

}  // namespace holefill
