holefill_module(fill SOURCES fill_mincut.cpp flow_grid.cpp holes.cpp smooth_caps.cpp cap_shape.cpp caps_volume.cpp DEPS holefill::volume holefill::mesh TBB::tbb Eigen3::Eigen)
