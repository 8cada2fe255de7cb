#pragma once
// The thread count each module gives its tbb::task_arena: what the caller
// asked for (> 0), but never more than the cores TBB sees, since asking for
// more only makes TBB print a warning on stderr (the library never prints);
// 0 = all cores.
#include <algorithm>
#include <atomic>
#include <cstddef>

#include <tbb/info.h>
#include <tbb/parallel_for.h>
#include <tbb/partitioner.h>
#include <tbb/task_arena.h>

namespace holefill {

inline int arena_threads(int requested) {
  return requested > 0 ? std::min(requested, tbb::info::default_concurrency()) : tbb::task_arena::automatic;
}

// f(i) for every i in [0, n) on the workers of `arena`, each worker taking
// the next i left in order: with the items sorted largest first, the
// largest start together and the small ones fill in round them (a
// parallel_for over the range may hand the two largest to one worker).
template <class F>
void for_each_in_order(tbb::task_arena& arena, std::size_t n, F f) {
  std::atomic<std::size_t> next{0};
  arena.execute([&] {
    tbb::parallel_for(
        0, arena.max_concurrency(),
        [&](int) {
          for (std::size_t i; (i = next.fetch_add(1)) < n;) f(i);
        },
        tbb::simple_partitioner{});
  });
}

}  // namespace holefill
