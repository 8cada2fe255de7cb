holefill_test(core_test SOURCES files_test.cpp DEPS holefill::core)
