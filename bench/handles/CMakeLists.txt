if(TARGET holefill_pipeline)
  holefill_bench(handles_bench SOURCES handles_bench.cpp
    DEPS holefill::handles holefill::fill holefill::merge holefill::scan holefill::ops holefill::synth)
endif()
