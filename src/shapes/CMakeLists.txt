holefill_module(shapes SOURCES shapes.cpp DEPS holefill::core holefill::mesh TBB::tbb)
