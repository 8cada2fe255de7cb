holefill_module(merge SOURCES merge.cpp
  DEPS holefill::core holefill::scan holefill::volume TBB::tbb)
