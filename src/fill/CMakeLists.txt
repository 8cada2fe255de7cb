holefill_module(fill SOURCES fill_mincut.cpp holes.cpp smooth_caps.cpp DEPS holefill::volume holefill::mesh TBB::tbb)
