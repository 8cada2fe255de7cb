holefill_module(ops SOURCES sweep.cpp step.cpp scanline_cache.cpp recipe.cpp diffuse.cpp
  DEPS holefill::core holefill::volume TBB::tbb Eigen3::Eigen)
