holefill_bench(vdb_bench SOURCES vdb_bench.cpp DEPS holefill::vdb holefill::volume)
