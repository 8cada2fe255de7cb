holefill_module(vdb SOURCES vdb.cpp scan.cpp DEPS holefill::volume)
# OpenVDB stays out of the public header, so users of holefill::vdb only
# link it.
target_link_libraries(holefill_vdb PRIVATE OpenVDB::openvdb TBB::tbb)
