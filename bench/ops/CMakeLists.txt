holefill_bench(ops_bench SOURCES ops_bench.cpp DEPS holefill::ops)
