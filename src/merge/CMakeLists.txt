# Built once the modules it stands on are (they are written in parallel).
if(TARGET holefill_scan AND TARGET holefill_volume)
  holefill_module(merge SOURCES merge.cpp
    DEPS holefill::core holefill::scan holefill::volume TBB::tbb)
endif()
