holefill_bench(extract_bench SOURCES extract_bench.cpp
  DEPS holefill::extract holefill::synth holefill::volume holefill::mesh)
