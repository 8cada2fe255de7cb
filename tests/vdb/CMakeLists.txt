# OpenVDB directly too: the tests look at the grids as other tools see them
# and build damaged and foreign files.
holefill_test(vdb_test SOURCES vdb_test.cpp DEPS holefill::vdb holefill::volume OpenVDB::openvdb TBB::tbb)
