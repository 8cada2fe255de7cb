holefill_module(ops SOURCES sweep.cpp scanline_cache.cpp recipe.cpp
  DEPS holefill::core holefill::volume TBB::tbb)
