holefill_bench(align_bench SOURCES align_bench.cpp DEPS holefill::align)
