holefill_bench(fill_bench SOURCES fill_bench.cpp
  DEPS holefill::fill holefill::merge holefill::scan holefill::ops holefill::volume)
