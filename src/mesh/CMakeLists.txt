holefill_module(mesh SOURCES marching_cubes.cpp cube_euler.cpp topology.cpp fill_fan.cpp compact.cpp fair.cpp
  DEPS holefill::core TBB::tbb Eigen3::Eigen)
