if(TARGET holefill_merge)
  holefill_bench(merge_bench SOURCES merge_bench.cpp DEPS holefill::merge holefill::scan holefill::volume)
endif()
