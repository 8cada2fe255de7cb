if(TARGET holefill_pipeline)
  holefill_bench(bench_pipeline SOURCES pipeline_bench.cpp DEPS holefill::pipeline)
endif()
