holefill_module(mesh SOURCES marching_cubes.cpp cube_euler.cpp topology.cpp fill_fan.cpp compact.cpp
  DEPS holefill::core TBB::tbb)
