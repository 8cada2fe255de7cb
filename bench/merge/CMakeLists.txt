if(TARGET holefill_merge AND TARGET holefill_pipeline)
  holefill_bench(merge_bench SOURCES merge_bench.cpp DEPS holefill::merge holefill::pipeline holefill::scan holefill::volume)
endif()
