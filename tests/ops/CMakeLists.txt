holefill_test(ops_test SOURCES ops_test.cpp DEPS holefill::ops)
