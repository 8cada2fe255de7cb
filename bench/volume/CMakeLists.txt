holefill_bench(volume_bench SOURCES volume_bench.cpp DEPS holefill::volume)
