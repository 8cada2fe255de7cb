holefill_test(fill_mincut_test SOURCES fill_mincut_test.cpp DEPS holefill::fill)
