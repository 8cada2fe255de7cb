holefill_test(align_test SOURCES align_test.cpp DEPS holefill::align holefill::shapes)
