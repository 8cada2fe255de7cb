holefill_module(core SOURCES files.cpp DEPS Threads::Threads TBB::tbb)
