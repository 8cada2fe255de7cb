holefill_module(core SOURCES errors.cpp files.cpp DEPS Threads::Threads TBB::tbb)
