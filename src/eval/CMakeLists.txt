holefill_module(eval SOURCES eval.cpp DEPS holefill::core TBB::tbb)
